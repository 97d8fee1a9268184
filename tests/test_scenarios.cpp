// Scenario files: the shipped ones read as the paper's cases, and every bad file is refused with
// one line naming the JSON path, before any work; the programs run from them.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/scenario/scenario.hpp"
#include "program_runs.hpp"
#include "temporary_folder.hpp"

namespace fs = std::filesystem;
using namespace ctol;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using nlohmann::json;

namespace {

const fs::path kScenarios = fs::path(CTOL_SOURCE_DIR) / "scenarios";

json shipped(const std::string& name) {
  std::ifstream in(kScenarios / (name + ".json"));
  return json::parse(in);
}

// The JSON path a document is refused at ("accepted" when it is not).
std::string refused_at(const json& document, const fs::path& file = kScenarios / "test.json") {
  try {
    scenario_from_json(document, file);
  } catch (const ScenarioError& e) {
    return e.path();
  }
  return "accepted";
}

using Run = test_support::ProgramRun;
using test_support::read_text;

Run run_program(const TemporaryFolder& scratch, const std::string& program,
                const std::string& arguments) {
  return test_support::run_shell(scratch.path(),
                                 fmt::format("{}/{} {}", CTOL_BINARY_DIR, program, arguments));
}

}  // namespace

TEST_CASE("scenarios: the shipped files are the paper's cases", "[scenarios]") {
  const Scenario fig2 = read_scenario_file(kScenarios / "fig2.json");
  CHECK(fig2.name == "fig2");
  CHECK(design_airspeed_mps(fig2) == 130.0);
  CHECK(start_airspeed_mps(fig2) == 100.0);
  const ScaledModel model = scale(dc8_default());
  CHECK(initial_state(fig2) == trim_level_flight(model, 100.0).state);
  CHECK(fig2.ode.method == OdeMethod::adams);
  CHECK(fig2.ode.relative_tolerance == 1e-10);
  CHECK(fig2.duration_s == 120.0);

  const Scenario fig6 = read_scenario_file(kScenarios / "fig6.json");
  CHECK(initial_state(fig6) == paper_initial_state(130.0, model.g));
  const Scenario exact = read_scenario_file(kScenarios / "fig6_exact_start.json");
  const State exact_start = initial_state(exact);
  CHECK(exact_start[4] != paper_initial_state(130.0, model.g)[4]);  // the pitch of eta_s(0)
  CHECK(exact_start.head<4>() == paper_initial_state(130.0, model.g).head<4>());

  const Scenario ideal = read_scenario_file(kScenarios / "noe_500m_60s_ideal.json");
  const Scenario limited = read_scenario_file(kScenarios / "noe_500m_60s_limited.json");
  CHECK(ideal.actuators.mode == ActuatorMode::ideal);
  CHECK(limited.actuators.mode == ActuatorMode::limited);
  CHECK(flown_plant(limited).actuators().limits.has_value());
  CHECK((*limited.command_parameters)["height_m"].get<double>() == 500.0);
  CHECK(to_json(limited)["command"]["parameters"]["speed_before_mps"].get<double>() == 130.0);
}

TEST_CASE("scenarios: every bad field is refused at its JSON path", "[scenarios]") {
  const json good = shipped("noe_500m_60s_limited");
  REQUIRE(refused_at(good) == "accepted");
  auto with = [&](const std::string& pointer, const json& value) {
    json d = good;
    d[json::json_pointer(pointer)] = value;
    return d;
  };
  auto without = [&](const std::string& key) {
    json d = good;
    d.erase(key);
    return d;
  };
  CHECK(refused_at(with("/colour", "red")) == "colour");
  CHECK(refused_at(without("duration_s")) == "duration_s");
  CHECK(refused_at(without("spec")) == "spec");
  CHECK(refused_at(with("/spec", json::array())) == "spec");
  CHECK(refused_at(with("/duration_s", "60")) == "duration_s");
  CHECK(refused_at(with("/duration_s", 1e5)) == "duration_s");
  CHECK(refused_at(with("/design_aircraft", 3)) == "design_aircraft");
  CHECK(refused_at(with("/flown_aircraft", "no_such_aircraft.json")) == "flown_aircraft");
  CHECK(refused_at(with("/actuators/mode", "clipped")) == "actuators.mode");
  CHECK(refused_at(with("/actuators/elevator_max_deg", 120)) == "actuators.elevator_max_deg");
  CHECK(refused_at(with("/actuators/thrust_to_weight_min", 5)) ==
        "actuators.thrust_to_weight_min");  // above the max
  CHECK(refused_at(with("/actuators/lag", 1)) == "actuators.lag");
  CHECK(refused_at(with("/initial_state", "level")) == "initial_state");
  CHECK(refused_at(with("/initial_state", json::array({0, 130, 0}))) == "initial_state");
  CHECK(refused_at(with("/command/type", "ridge")) == "command.type");
  CHECK(refused_at(with("/command/speed", 1)) == "command.speed");
  CHECK(refused_at(with("/command/parameters/height_m", 1e6)) == "command.parameters.height_m");
  CHECK(refused_at(with("/command/parameters/heigth_m", 1)) == "command.parameters.heigth_m");
  CHECK(refused_at(with("/integrator/name", "euler")) == "integrator.name");
  CHECK(refused_at(with("/integrator/parameters/relative_tolerance", 0)) ==
        "integrator.parameters.relative_tolerance");
  CHECK(refused_at(json::array()) == "(top level)");

  json given = with("/initial_state", json::array({0, 130, 0, 0, 0.02, 0}));
  const Scenario s = scenario_from_json(given, kScenarios / "test.json");
  CHECK(s.initial_state == InitialStateKind::given);
  CHECK(initial_state(s) == state_from_si(s.given_initial_state_si, scale(dc8_default()).g));
  // The specification belongs to the specification's reader: only its being an object is checked.
  CHECK(refused_at(with("/spec/anything", json::array({1, 2}))) == "accepted");
}

TEST_CASE("scenarios: a file's paths are relative to it; duplicated keys are refused",
          "[scenarios]") {
  const TemporaryFolder scratch;
  fs::create_directories(scratch / "aircraft");
  std::ofstream(scratch / "aircraft" / "dc8.json") << to_json(dc8_default()).dump();
  json d = shipped("fig6");
  d["flown_aircraft"] = "aircraft/dc8.json";
  std::ofstream(scratch / "mine.json") << d.dump();
  const Scenario s = read_scenario_file(scratch / "mine.json");
  CHECK(s.name == "mine");
  CHECK(s.flown_aircraft_source == "aircraft/dc8.json");
  CHECK(scale(s.flown_aircraft).g == scale(dc8_default()).g);

  std::ofstream(scratch / "twice.json") << R"({"duration_s": 1, "duration_s": 2})";
  CHECK_THROWS_WITH(read_scenario_file(scratch / "twice.json"),
                    Catch::Contains("key 'duration_s' appears twice"));
  std::ofstream(scratch / "broken.json") << "{";
  CHECK_THROWS_AS(read_scenario_file(scratch / "broken.json"), ScenarioError);
}

namespace {

// The ScenarioError a file of `text` gets from the reader, or none.
std::optional<ScenarioError> file_error(const TemporaryFolder& scratch, const std::string& text) {
  const fs::path file = scratch / "hostile.json";
  std::ofstream(file, std::ios::binary) << text;
  try {
    read_scenario_file(file);
  } catch (const ScenarioError& e) {
    return e;
  }
  return std::nullopt;
}

// The text of the shipped fig6 with `from` replaced by `to` (once).
std::string fig6_text_with(const std::string& from, const std::string& to) {
  std::string text = read_text(kScenarios / "fig6.json");
  const std::size_t at = text.find(from);
  REQUIRE(at != std::string::npos);
  return text.replace(at, from.size(), to);
}

}  // namespace

TEST_CASE("scenarios: the file reader refuses what the suite's JSON parse refuses, at its place",
          "[scenarios]") {
  const TemporaryFolder scratch;
  const auto overflow =
      file_error(scratch, fig6_text_with("\"duration_s\": 120,\n  \"integrator\"",
                                         "\"duration_s\": 1e400,\n  \"integrator\""));
  REQUIRE(overflow);
  CHECK(overflow->path() == "duration_s");
  CHECK(overflow->reason() == "not valid JSON: number overflow parsing '1e400'");
  const auto after_nul =
      file_error(scratch, read_text(kScenarios / "fig6.json") + std::string("\0{}", 3));
  REQUIRE(after_nul);
  CHECK(after_nul->path() == "(top level)");
  CHECK_THAT(after_nul->reason(), Catch::Contains("NUL byte"));
  const auto nested_twice = file_error(
      scratch, fig6_text_with("\"height_m\": 250,", "\"height_m\": 250, \"height_m\": 500,"));
  REQUIRE(nested_twice);
  CHECK(nested_twice->path() == "command.parameters");
  CHECK(nested_twice->reason() == "not valid JSON: key 'height_m' appears twice in one object");
  const auto deep = file_error(
      scratch, fig6_text_with("\"spec\": {", "\"spec\": {\"x\": " + std::string(16, '[') +
                                                 std::string(16, ']') + ","));
  REQUIRE(deep);
  CHECK(deep->reason() == "not valid JSON: nested deeper than 16 levels");
}

TEST_CASE("scenarios: integrator, parameters, max_step and actuator overrides refused by name",
          "[scenarios]") {
  const json good = shipped("noe_500m_60s_limited");
  const fs::path file = kScenarios / "test.json";
  auto reason = [&](const json& document) {
    try {
      scenario_from_json(document, file);
    } catch (const ScenarioError& e) {
      return e.path() + ": " + e.reason();
    }
    return std::string("accepted");
  };
  auto with = [&](const std::string& pointer, const json& value) {
    json d = good;
    d[json::json_pointer(pointer)] = value;
    return d;
  };
  json no_parameters = good;
  no_parameters["integrator"].erase("parameters");
  CHECK_THAT(reason(no_parameters), StartsWith("integrator.parameters: missing"));
  CHECK(reason(with("/integrator/parameters", nullptr)) ==
        "integrator.parameters: must be an object, not null");
  no_parameters = good;
  no_parameters["command"].erase("parameters");
  CHECK_THAT(reason(no_parameters), StartsWith("command.parameters: missing"));
  CHECK(reason(with("/integrator/parameters/max_step", 1e-300)) ==
        "integrator.parameters.max_step: 1e-300 is out of range: must be 0 (no limit) or at least "
        "1e-09 s");
  CHECK(reason(with("/integrator/parameters/max_step", 1e-9)) == "accepted");
  CHECK(reason(with("/integrator/parameters/max_step", 0.0)) == "accepted");
  // Overrides of the limits are for limited actuators only.
  json ideal = with("/actuators/mode", "ideal");
  CHECK(reason(ideal) == "accepted");
  ideal["actuators"]["elevator_max_deg"] = 20.0;
  CHECK(reason(ideal) ==
        "actuators.elevator_max_deg: a limit needs mode \"limited\" (ideal actuators act as "
        "commanded)");
  // Each fault of the limits is at its own key, in the file's names and units.
  CHECK_THAT(reason(with("/actuators/elevator_max_deg", 0.0)),
             StartsWith("actuators.elevator_max_deg: 0.0 is out of range"));
  CHECK(reason(with("/actuators/thrust_to_weight_min", 5.0)) ==
        "actuators.thrust_to_weight_min: 5 must be at least 0 and below thrust_to_weight_max");
  json rate = with("/actuators/elevator_rate_max_degps", 30.0);
  rate["actuators"]["elevator_time_constant_s"] = 0.0;
  CHECK(reason(rate) ==
        "actuators.elevator_rate_max_degps: 30 deg/s needs elevator_time_constant_s above 0");
}

TEST_CASE("scenarios: a hostile name is echoed short and escaped, never whole", "[scenarios]") {
  const json good = shipped("fig6");
  const std::string name = std::string(100000, 'n') + "\x1b[2J";
  auto message = [&](const std::string& pointer) {
    json d = good;
    d[json::json_pointer(pointer)] = name;
    try {
      scenario_from_json(d, kScenarios / "test.json");
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  for (const char* pointer : {"/command/type", "/integrator/name", "/initial_state",
                              "/actuators/mode", "/flown_aircraft"}) {
    INFO(pointer);
    const std::string text = message(pointer);
    CHECK(text.size() < 600);
    CHECK(text.find('\x1b') == std::string::npos);
  }
  // A hostile key in the flown aircraft's file is quoted short too.
  const TemporaryFolder scratch;
  json aircraft = to_json(dc8_default());
  aircraft[name] = 1.0;
  std::ofstream(scratch / "hostile_aircraft.json") << aircraft.dump();
  json flown = good;
  flown["flown_aircraft"] = (scratch / "hostile_aircraft.json").string();
  try {
    scenario_from_json(flown, kScenarios / "test.json");
    FAIL("accepted");
  } catch (const ScenarioError& e) {
    CHECK(e.path() == "flown_aircraft");
    CHECK_THAT(e.reason(), Contains("unknown key 'nnnn") && Contains("(100004 bytes)"));
    CHECK(std::string(e.what()).size() < 600);
  }
  json unknown_key = good;
  unknown_key[name] = 1;
  try {
    scenario_from_json(unknown_key, kScenarios / "test.json");
    FAIL("accepted");
  } catch (const ScenarioError& e) {
    CHECK(e.path() == name);  // the data is whole, its message short
    CHECK(std::string(e.what()).size() < 600);
  }
  CHECK_THAT(message("/command/type"),
             Contains("unknown command 'nnnn") && Contains("\\x1b[2J' (100004 bytes)"));
}

TEST_CASE("scenarios: a program names a missing integrator as missing", "[scenarios]") {
  const TemporaryFolder scratch;
  json d = shipped("fig6");
  d.erase("integrator");
  std::ofstream(scratch / "no_integrator.json") << d.dump();
  const Run r = run_program(scratch, "fig6",
                            "--smoke --scenario " + (scratch / "no_integrator.json").string() +
                                " --out " + (scratch / "out").string());
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.stderr_text, Contains("no_integrator.json': integrator: missing"));
}

TEST_CASE("scenarios: programs refuse a bad file with one line, exit 1, and leave --out",
          "[scenarios]") {
  const TemporaryFolder scratch;
  json d = shipped("fig2");
  d["command"]["parameters"]["speed_mps"] = -1;
  std::ofstream(scratch / "bad.json") << d.dump();
  fs::create_directories(scratch / "out");
  std::ofstream(scratch / "out" / "metrics.json") << "{}";
  for (const char* program : {"fig2", "fig6"}) {
    const Run r = run_program(
        scratch, program,
        "--scenario " + (scratch / "bad.json").string() + " --out " + (scratch / "out").string());
    CHECK(r.exit_code == 1);
    CHECK(r.stderr_text.find("command.parameters.speed_mps") != std::string::npos);
    CHECK(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n') == 1);
    CHECK(read_text(scratch / "out" / "metrics.json") == "{}");
  }
  const Run trim_start = run_program(scratch, "fig6",
                                     "--scenario " + (kScenarios / "fig2.json").string() +
                                         " --smoke --out " + (scratch / "fig6").string());
  CHECK(trim_start.exit_code == 1);
  CHECK(trim_start.stderr_text.find("initial_state") != std::string::npos);
}

TEST_CASE("scenarios: fig2 and fig6 run from a scenario, with its integrator", "[scenarios]") {
  const TemporaryFolder scratch;
  const Run fig6 =
      run_program(scratch, "fig6",
                  "--scenario " + (kScenarios / "fig6_exact_start.json").string() +
                      " --smoke --integrator dop853 --out " + (scratch / "fig6").string());
  REQUIRE(fig6.exit_code == 0);
  std::ifstream in(scratch / "fig6" / "metrics.json");
  const json metrics = json::parse(in);
  CHECK(metrics["scenario"]["integrator"]["name"] == "dop853");
  CHECK(metrics["scenario"]["initial_state"] == "exact_start");
  CHECK(metrics["cases"]["paper_initial_state"]["max_total_error_m"].get<double>() < 1.0);
}

TEST_CASE("scenarios: the methods and integrators of the registries are listed", "[scenarios]") {
  const TemporaryFolder scratch;
  const Run methods = run_program(scratch, "compare", "--list-methods");
  CHECK(methods.exit_code == 0);
  for (const char* name : {"naive_inversion:", "approximate_minimum_phase:", "feedback_only:",
                           "feedforward_feedback:", "    lambda: number in (0, 1000]"}) {
    CHECK(methods.stdout_text.find(name) != std::string::npos);
  }
  for (const char* program : {"fig2", "fig6", "compare"}) {
    const Run integrators = run_program(scratch, program, "--list-integrators");
    CHECK(integrators.exit_code == 0);
    CHECK(integrators.stdout_text.find("arkode_fehlberg:") != std::string::npos);
    const Run unknown = run_program(scratch, program, "--integrator euler");
    CHECK(unknown.exit_code == 2);
    CHECK(unknown.stderr_text.find("unknown integrator 'euler'") != std::string::npos);
  }
  for (const char* program : {"envelope", "robustness", "turbulence"}) {
    const Run integrators = run_program(scratch, program, "--list-integrators");
    CHECK(integrators.exit_code == 0);
    CHECK(integrators.stderr_text.empty());
    CHECK(integrators.stdout_text.find("verner7:") != std::string::npos);
  }
  for (const char* program : {"envelope", "robustness"}) {
    const Run integrators = run_program(scratch, program, "--list-integrators");
    CHECK(integrators.stdout_text.find("fastest_equal_accuracy\n  per run") != std::string::npos);
    CHECK(integrators.stdout_text.find("verner7 at rtol 1e-06") != std::string::npos);
  }
}

TEST_CASE("scenarios: compare takes any subset of the registered methods, each once",
          "[scenarios]") {
  const TemporaryFolder scratch;
  const std::string out = " --out " + (scratch / "compare").string();
  const Run twice = run_program(scratch, "compare", "--methods feedback_only,feedback_only" + out);
  CHECK(twice.exit_code == 2);
  CHECK(twice.stderr_text.find("'feedback_only' is listed twice") != std::string::npos);
  const Run idle = run_program(scratch, "compare", "--thrust-to-weight-min 0.5" + out);
  CHECK(idle.exit_code == 2);
  CHECK(idle.stderr_text.find("thrust") != std::string::npos);
  const Run naive = run_program(scratch, "compare", "--methods naive_inversion" + out);
  CHECK(naive.exit_code == 0);
  CHECK(naive.stdout_text.find("| naive_inversion | noe_250m_120s |") != std::string::npos);
  CHECK(naive.stdout_text.find("feedback_only") == std::string::npos);
}

TEST_CASE("scenarios: compare --smoke keeps the --lambdas it is given", "[scenarios]") {
  const TemporaryFolder scratch;
  const Run r = run_program(scratch, "compare",
                            "--smoke --methods approximate_minimum_phase --lambdas 3,5 --out " +
                                (scratch / "compare").string());
  REQUIRE(r.exit_code == 0);
  std::ifstream in(scratch / "compare" / "lambda_sweep.csv");
  std::vector<std::string> first_cells;
  for (std::string line; std::getline(in, line);)
    first_cells.push_back(line.substr(0, line.find(',')));
  CHECK(first_cells == std::vector<std::string>{"lambda", "3", "5"});
}

TEST_CASE("scenarios: compare runs every method on scenario files, each with its actuators",
          "[scenarios]") {
  const TemporaryFolder scratch;
  const Run r = run_program(scratch, "compare",
                            "--methods feedback_only,feedforward_feedback --smoke --scenario " +
                                (kScenarios / "noe_500m_60s_limited.json").string() +
                                " --scenario " + (kScenarios / "fig6_exact_start.json").string() +
                                " --out " + (scratch / "compare").string());
  REQUIRE(r.exit_code == 0);
  CHECK(r.stdout_text.find("compare: 2 methods x 2 scenarios") != std::string::npos);
  std::ifstream in(scratch / "compare" / "metrics.json");
  const json metrics = json::parse(in);
  const json& limited = metrics["methods"]["feedback_only"]["noe_500m_60s_limited"];
  CHECK(limited.contains("limited"));
  CHECK(!limited.contains("ideal"));
  CHECK(metrics["methods"]["feedforward_feedback"]["fig6_exact_start"]["ideal"]["max_total_error_m"]
            .get<double>() < 1e-3);
  CHECK(metrics["manoeuvres"]["fig6_exact_start"]["initial_state"] == "exact_start");
  CHECK(fs::exists(scratch / "compare" / "errors_noe_500m_60s_limited_limited.csv"));
  const Run both = run_program(scratch, "compare",
                               "--plant " + (kScenarios / "fig2.json").string() + " --scenario " +
                                   (kScenarios / "fig2.json").string());
  CHECK(both.exit_code == 2);
  fs::create_directories(scratch / "copy");
  fs::copy_file(kScenarios / "fig6.json", scratch / "copy" / "fig6.json");
  const Run same_name = run_program(scratch, "compare",
                                    "--smoke --scenario " + (kScenarios / "fig6.json").string() +
                                        " --scenario " + (scratch / "copy" / "fig6.json").string());
  CHECK(same_name.exit_code == 2);
  CHECK(same_name.stderr_text.find("two files named 'fig6'") != std::string::npos);
}
