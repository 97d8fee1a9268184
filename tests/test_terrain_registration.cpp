// The terrain command by name: a scenario names it `terrain`, the registry checks its parameters
// and the factory reads the profile relative to the scenario's folder.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/reference/command_registry.hpp"
#include "ctol/reference/terrain_command.hpp"
#include "ctol/scenario/scenario.hpp"

using namespace ctol;
using nlohmann::json;

namespace {
const std::filesystem::path kScenarios = std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios";
}

TEST_CASE("the terrain command is registered and built from its parameters", "[terrain]") {
  REQUIRE(CommandRegistry::instance().contains("terrain"));
  const json parameters = {
      {"profile", "terrain/ridge_valley.csv"}, {"clearance_m", 25.0}, {"speed_mps", 130.0}};
  const auto command = make_command("terrain", parameters, kScenarios);
  const auto* terrain = dynamic_cast<const TerrainCommand*>(command.get());
  REQUIRE(terrain != nullptr);
  CHECK(terrain->parameters().clearance_m == 25.0);
  CHECK(terrain->parameters().smoothing_m == 250.0);  // the default
  CHECK(command->at(50.0).x == Approx(130.0 * 50.0));
}

TEST_CASE("bad terrain parameters are refused naming their JSON path", "[terrain]") {
  const auto refused = [](const json& parameters) {
    try {
      make_command("terrain", parameters, kScenarios, "command.parameters");
    } catch (const ParameterError& e) {
      return e.path();
    }
    return std::string("accepted");
  };
  const json good = {
      {"profile", "terrain/ridge_valley.csv"}, {"clearance_m", 25.0}, {"speed_mps", 130.0}};
  json p = good;
  p["clearance_m"] = 0.0;
  CHECK(refused(p) == "command.parameters.clearance_m");
  p = good;
  p["height_m"] = 1.0;
  CHECK(refused(p) == "command.parameters.height_m");
  p = good;
  p.erase("speed_mps");
  CHECK(refused(p) == "command.parameters.speed_mps");
  p = good;
  p["profile"] = "terrain/no_such_profile.csv";
  CHECK(refused(p) == "command.parameters.profile");  // the reader names the file
}

TEST_CASE("the terrain scenario reads and flies the shipped profile", "[terrain]") {
  const Scenario s = read_scenario_file(kScenarios / "terrain_ridge_valley.json");
  CHECK(s.command_type == "terrain");
  const auto* terrain = dynamic_cast<const TerrainCommand*>(s.command.get());
  REQUIRE(terrain != nullptr);
  CHECK(terrain->parameters().clearance_m == 25.0);
  CHECK(terrain->profile().x_m.back() == 15000.0);
  CHECK(design_airspeed_mps(s) == 130.0);
}
