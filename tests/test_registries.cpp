// Commands, controllers and integrators by name: strict parameters, and every registration of
// the static core library present in a program that links it.
#include <algorithm>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/reference/command_registry.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

bool has(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// A program's own controller, registered in its own source as a core one is.
std::unique_ptr<Controller> make_test_controller(const DesignContext& c, const json& p) {
  json gains = p;
  gains.erase("scale");
  return make_controller("feedback_only", c, gains);
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "test_registered_controller",
               .summary = "the printed feedback-only controller, registered by a test",
               .parameters =
                   [] {
                     ParameterList list = feedback_gain_parameters(printed_gains_feedback_only());
                     list.push_back(
                         {.name = "scale", .default_value = 1.0, .description = "unused"});
                     return list;
                   }(),
               .make = make_test_controller});

TEST_CASE("parameters: unknown keys, wrong types, ranges and missing values name the path",
          "[registries]") {
  const ParameterList list = {{.name = "height_m",
                               .default_value = 250.0,
                               .description = "h",
                               .minimum = -10.0,
                               .maximum = 1e5},
                              {.name = "mode",
                               .type = ParameterType::text,
                               .default_value = std::string("a"),
                               .description = "m",
                               .choices = {"a", "b"}},
                              {.name = "k",
                               .type = ParameterType::numbers,
                               .description = "k",
                               .size = 2,
                               .required = true}};
  auto refused = [&](const json& given) {
    try {
      checked_parameters(given, list, "command.parameters");
    } catch (const ParameterError& e) {
      return e.path();
    }
    return std::string("accepted");
  };
  CHECK(refused({{"k", {1, 2}}, {"heigth_m", 1}}) == "command.parameters.heigth_m");
  CHECK(refused({{"k", {1, 2}}, {"height_m", "high"}}) == "command.parameters.height_m");
  CHECK(refused({{"k", {1, 2}}, {"height_m", -11}}) == "command.parameters.height_m");
  CHECK(refused({{"k", {1, 2}}, {"mode", "c"}}) == "command.parameters.mode");
  CHECK(refused({{"k", {1, 2, 3}}}) == "command.parameters.k");
  CHECK(refused({{"k", {1, "x"}}}) == "command.parameters.k[1]");
  CHECK(refused(json::object()) == "command.parameters.k");
  CHECK(refused(json::array()) == "command.parameters");
  const json checked = checked_parameters({{"k", {1, 2}}}, list, "p");
  CHECK(checked["height_m"].get<double>() == 250.0);
  CHECK(checked["mode"].get<std::string>() == "a");
  CHECK_THROWS_WITH(checked_parameters({{"k", {1, 2}}, {"height_m", 1e6}}, list, "p"),
                    Catch::Contains("p.height_m: 1000000.0 is out of range"));
}

TEST_CASE("commands by name: noe is the NOE manoeuvre of eq (43)", "[registries]") {
  CHECK(has(CommandRegistry::instance().names(), "noe"));
  const auto command =
      make_command("noe", {{"height_m", 500.0}, {"duration_s", 60.0}, {"speed_before_mps", 100.0}});
  const NoeManeuver expected(NoeParameters{
      .speed_mps = 130.0, .height_m = 500.0, .duration_s = 60.0, .speed_before_mps = 100.0});
  for (const double t : {-1.0, 0.0, 13.7, 59.9, 61.0}) {
    CHECK(command->at(t).z == expected.at(t).z);
    CHECK(command->at(t).x_dot == expected.at(t).x_dot);
    CHECK(command->at(t).z_ddot == expected.at(t).z_ddot);
  }
  CHECK_THROWS_WITH(make_command("ridge", {}),
                    Catch::Contains("unknown command 'ridge'") && Catch::Contains("noe"));
  CHECK_THROWS_WITH(make_command("noe", {{"duration_s", 0.0}}, {}, "command.parameters"),
                    Catch::StartsWith("command.parameters.duration_s: 0.0 is out of range"));
}

TEST_CASE("controllers by name: the built-in four and a program's own are registered",
          "[registries]") {
  const std::vector<std::string> names = ControllerRegistry::instance().names();
  // The four of the core by rank, simplest first, then the rest by name.
  REQUIRE(names.size() >= 5);
  CHECK(std::vector<std::string>(names.begin(), names.begin() + 4) ==
        std::vector<std::string>{"naive_inversion", "approximate_minimum_phase", "feedback_only",
                                 "feedforward_feedback"});
  CHECK(has(names, "test_registered_controller"));
  CHECK_THROWS_WITH(
      ControllerRegistry::instance().find("pid"),
      Catch::Contains("unknown controller 'pid'") && Catch::Contains("feedforward_feedback"));
}

TEST_CASE("controllers by name: a program's controller flies as the built-in one it wraps",
          "[registries]") {
  const Plant plant(dc8_default());
  const auto command = make_command("noe", {{"duration_s", 10.0}, {"height_m", 20.0}});
  DesignContext context{.design_model = plant.model(), .command = command};
  const auto by_name = make_controller("test_registered_controller", context, {{"scale", 2.0}});
  const auto built_in = make_controller("feedback_only", context, json::object());
  SimulationOptions options;
  options.duration_s = 10.0;
  const State start = trim_level_flight(plant.model(), 130.0).state;
  const TrackingMetrics a = tracking_metrics(simulate_closed_loop(plant, *by_name, start, options));
  const TrackingMetrics b =
      tracking_metrics(simulate_closed_loop(plant, *built_in, start, options));
  CHECK(a.max_total_error_m == b.max_total_error_m);
  CHECK(a.max_total_error_m > 0.0);
  CHECK_THROWS_AS(make_controller("feedback_only", context, {{"k", {1, 2, 3}}}), ParameterError);
  CHECK_THROWS_AS(make_controller("approximate_minimum_phase", context, {{"lambda", 0.0}}),
                  ParameterError);
}

TEST_CASE("integrators by name: each method with the figures' tolerances", "[registries]") {
  const std::vector<std::string> names = IntegratorRegistry::instance().names();
  CHECK(names == std::vector<std::string>{"cvode_adams", "cvode_bdf", "arkode_dormand_prince",
                                          "arkode_fehlberg", "dop853", "verner7"});
  for (const std::string& name : names) {
    const OdeOptions o = integrator_options(name, json::object());
    CHECK(integrator_name(o) == name);
    CHECK(o.relative_tolerance == 1e-10);
    CHECK(o.absolute_tolerance == 1e-12);
  }
  const OdeOptions adams = integrator_options("cvode_adams", json::object());
  CHECK(adams.max_order == 0);  // CVODE's default order: the figures' setting
  CHECK(describe(adams) == "cvode-adams");
  CHECK(integrator_options("cvode_bdf", {{"max_order", 3}}).max_order == 3);
  CHECK_THROWS_WITH(integrator_options("cvode_bdf", {{"max_order", 2.5}}, "integrator.parameters"),
                    Catch::StartsWith("integrator.parameters: max_order must be a whole number"));
  CHECK_THROWS_WITH(integrator_options("dop853", {{"relative_tolerance", 0.1}}, "i"),
                    Catch::StartsWith("i.relative_tolerance: 0.1 is out of range"));
  CHECK_THROWS_WITH(integrator_options("rk4", {}), Catch::Contains("unknown integrator 'rk4'"));
}

// A registered name stands in comma-separated lists, table cells and file names: one rule for
// every registry, which the registration of a name outside it (at static initialisation, or from
// Python) refuses.
TEST_CASE("registries: every name keeps the rule of registered names", "[registries]") {
  for (const char* kept : {"noe", "feedback_only", "cvode_bdf", "a", "A-9_b"}) {
    INFO(kept);
    CHECK(registered_name_problem(kept).empty());
  }
  for (const char* refused : {"", "a|b", "a,b", "1a", "_a", "-a", "a b", "a.b", "a\nb", "\xff"}) {
    INFO(refused);
    CHECK_FALSE(registered_name_problem(refused).empty());
  }
  CHECK(registered_name_problem(std::string(64, 'a')).empty());
  CHECK_FALSE(registered_name_problem(std::string(65, 'a')).empty());
  CHECK(registered_name_problem("a|b") ==
        "name 'a|b' is not a registered name (1 to 64 characters: a letter, then letters, "
        "digits, '_' or '-')");
  std::vector<std::string> names = ControllerRegistry::instance().names();
  for (const std::string& n : CommandRegistry::instance().names()) names.push_back(n);
  for (const std::string& n : IntegratorRegistry::instance().names()) names.push_back(n);
  for (const std::string& name : names) {
    INFO(name);
    CHECK(registered_name_problem(name).empty());
  }
}

TEST_CASE("registries: an unknown name is quoted short and escaped", "[registries]") {
  const std::string name = std::string(100000, 'x') + "\n";
  try {
    (void)ControllerRegistry::instance().find(name);
    FAIL("an unknown controller was found");
  } catch (const InputError& e) {
    const std::string message = e.what();
    CHECK(message.find("(100001 bytes)") != std::string::npos);
    CHECK(message.find('\n') == std::string::npos);
    CHECK(message.size() < 400);
  }
}
