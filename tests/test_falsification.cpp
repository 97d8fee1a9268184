// Falsification on the aircraft: problem files read strictly, the scenario of an input, the wind
// signal, the robustness of a requirement, the known answers (the NOE box's brute-force grid has
// violating cells and every falsifier finds one; the gentle box falsifies for no falsifier and no
// seed), the validator (untampered results accepted; a changed robustness, a flipped verdict, an
// input outside its range and a row over its budget rejected) and shards merged into the whole.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsification_campaign.hpp"
#include "ctol/falsification/falsification_problem.hpp"
#include "ctol/falsification/falsification_verify.hpp"
#include "ctol/model/wind_signal.hpp"
#include "ctol/sweep/sweep.hpp"
#include "program_runs.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

fs::path problem_folder() {
  return fs::path(CTOL_SOURCE_DIR) / "scenarios" / "falsification";
}

fs::path problem_file(const std::string& name) {
  return problem_folder() / (name + ".json");
}

json problem_document(const std::string& name) {
  std::ifstream in(problem_file(name));
  return json::parse(in);
}

// The JSON path the problem error names for `document` (as if in the shipped folder).
std::string refused_path(const json& document) {
  try {
    falsification_problem_from_json(document, problem_folder() / "edited.json");
  } catch (const FalsificationProblemError& e) {
    return e.path();
  }
  return "(accepted)";
}

std::vector<std::string> lines_of(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

void write_lines(const fs::path& file, const std::vector<std::string>& lines) {
  std::ofstream out(file);
  for (const auto& line : lines) out << line << "\n";
}

std::vector<std::string> cells_of(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  for (std::size_t comma; (comma = line.find(',', start)) != std::string::npos; start = comma + 1) {
    cells.push_back(line.substr(start, comma - start));
  }
  cells.push_back(line.substr(start));
  return cells;
}

std::string joined(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) line += (i ? "," : "") + cells[i];
  return line;
}

// A small campaign run and committed to `out`, as the program does.
void run_campaign(const CampaignSettings& settings, const fs::path& out) {
  const FalsificationCampaign campaign(settings);
  SweepOptions options;
  options.threads = 2;
  options.progress = false;
  const SweepRows rows = run_sweep(campaign, options);
  commit_sweep_results(campaign, Shard{}, rows.rows, out);
}

CampaignSettings small_settings() {
  CampaignSettings s;
  s.problem_files = {problem_file("noe_box"), problem_file("noe_gentle")};
  s.controllers = {"feedforward_feedback"};
  s.falsifiers = {"random", "bobyqa_restarts"};
  s.repetitions = 2;
  s.budget = 4;
  s.grids = false;
  return s;
}

}  // namespace

TEST_CASE("falsification problems: the shipped files are read, each with inputs and a requirement",
          "[falsification]") {
  const auto problems = read_falsification_problems(problem_folder());
  std::vector<std::string> names;
  for (const auto& p : problems) names.push_back(p.name);
  for (const char* name : {"noe_box", "noe_gentle", "noe_gusts", "noe_coefficients", "terrain"}) {
    CHECK(std::count(names.begin(), names.end(), name) == 1);
  }
  const FalsificationProblem gusts = read_falsification_problem(problem_file("noe_gusts"));
  CHECK(gusts.gust_points == 10);
  REQUIRE(gusts.inputs.size() == 20);
  CHECK(gusts.inputs[0].name == "u_g_1");
  CHECK(gusts.inputs[19].name == "w_g_10");
  CHECK(gusts.inputs[19].min == -gusts.inputs[19].max);
  CHECK_FALSE(command_is_fixed(read_falsification_problem(problem_file("noe_box"))));
  CHECK(command_is_fixed(gusts));
}

TEST_CASE("falsification problems: a bad document is refused naming its JSON path",
          "[falsification]") {
  const json box = problem_document("noe_box");
  CHECK(refused_path(box) == "(accepted)");
  auto edited = [&](auto change) {
    json d = box;
    change(d);
    return refused_path(d);
  };
  CHECK(edited([](json& d) { d["colour"] = 1; }) == "colour");
  CHECK(edited([](json& d) { d.erase("description"); }) == "description");
  CHECK(edited([](json& d) { d["inputs"][1]["max"] = 10; }) == "inputs[1].max");
  CHECK(edited([](json& d) { d["inputs"][0]["min"] = "low"; }) == "inputs[0].min");
  CHECK(edited([](json& d) { d["inputs"][0]["path"] = "command.nothing.height_m"; }) ==
        "inputs[0].path");
  CHECK(edited([](json& d) { d["inputs"][0]["coefficient_error"] = "CL_alpha"; }) == "inputs[0]");
  CHECK(edited([](json& d) { d["inputs"][1]["name"] = "height_m"; }) == "inputs[1].name");
  CHECK(edited([](json& d) { d["grid"] = {8}; }) == "grid");
  CHECK(edited([](json& d) {
          d["requirement"] = {{"limits", {"pitch_deg.average"}}};
        }) == "requirement.limits[0]");
  CHECK(edited([](json& d) {
          d["gusts"] = {{"points", 0}, {"u_g_max_mps", 1}, {"w_g_max_mps", 1}};
        }) == "gusts.points");
  CHECK(edited([](json& d) {
          d["set"] = {{"command.parameters.speed_mps", "fast"}};
        }) == "inputs (every one at its min)");
  // A height the NOE command refuses, at the bound: the scenario's own check, at the input's max.
  CHECK(edited([](json& d) { d["inputs"][0]["max"] = 1e8; }) == "inputs (every one at its max)");
  json coefficients = problem_document("noe_coefficients");
  coefficients["inputs"][2]["coefficient_error"] = "CL_beta";
  CHECK(refused_path(coefficients) == "inputs[2].coefficient_error");
  coefficients = problem_document("noe_coefficients");
  coefficients["inputs"][2]["min"] = -1.0;
  CHECK(refused_path(coefficients) == "inputs[2].min");
}

TEST_CASE("falsification problems: an input makes its scenario", "[falsification]") {
  const FalsificationProblem box = read_falsification_problem(problem_file("noe_box"));
  const Scenario s = scenario_of_input(box, {300.0, 80.0});
  CHECK((*s.command_parameters)["height_m"] == 300.0);
  CHECK((*s.command_parameters)["duration_s"] == 80.0);
  CHECK(s.duration_s == 150.0);  // the problem's "set"
  CHECK_THROWS_AS(scenario_of_input(box, {300.0}), InputError);
  CHECK_THROWS_AS(scenario_of_input(box, {1001.0, 80.0}), InputError);
  CHECK_THROWS_AS(scenario_of_input(box, {std::nan(""), 80.0}), InputError);

  const FalsificationProblem coefficients =
      read_falsification_problem(problem_file("noe_coefficients"));
  std::vector<double> errors(8, 0.0);
  errors[0] = 0.03;  // CL_alpha
  const Scenario perturbed = scenario_of_input(coefficients, errors);
  CHECK(perturbed.flown_aircraft.CL_alpha.value ==
        Approx(1.03 * perturbed.design_aircraft.CL_alpha.value));
  CHECK(perturbed.flown_aircraft.CL0.value == perturbed.design_aircraft.CL0.value);

  const FalsificationProblem gusts = read_falsification_problem(problem_file("noe_gusts"));
  std::vector<double> points(20, 0.0);
  points[0] = 0.5;     // u_g at t_1 = 12 s
  points[19] = -0.25;  // w_g at t_10 = 120 s
  const Scenario windy = scenario_of_input(gusts, points);
  REQUIRE(windy.wind_signal);
  CHECK(windy.wind_signal->at(12.0).u_mps == Approx(0.5));
  CHECK(windy.wind_signal->at(120.0).w_mps == Approx(-0.25));
  CHECK(windy.wind_signal->at(0.0).u_mps == 0.0);
}

TEST_CASE("falsification problems: an initial-state offset moves the start", "[falsification]") {
  json d = problem_document("noe_gentle");
  d["inputs"] = {{{"name", "z_offset_m"}, {"initial_state", "z_m"}, {"min", -2}, {"max", 2}}};
  d.erase("grid");
  const FalsificationProblem p =
      falsification_problem_from_json(d, problem_folder() / "offsets.json");
  const Scenario s = scenario_of_input(p, {1.5});
  CHECK(s.initial_state == InitialStateKind::given);
  const Scenario none = scenario_of_input(p, {0.0});
  CHECK(s.given_initial_state_si[2] == Approx(none.given_initial_state_si[2] + 1.5));
  CHECK(s.given_initial_state_si[1] == none.given_initial_state_si[1]);
}

TEST_CASE("wind signal: zero at the start, each control point met, smooth and bounded between",
          "[falsification]") {
  const ControlPointWind wind({1.0, -2.0, 0.5}, {0.0, 3.0, 3.0}, 30.0);  // points at 10, 20, 30 s
  CHECK(wind.at(0.0).u_mps == 0.0);
  CHECK(wind.at(-1.0).u_mps == 0.0);
  CHECK(wind.at(10.0).u_mps == 1.0);
  CHECK(wind.at(20.0).u_mps == -2.0);
  CHECK(wind.at(30.0).w_mps == 3.0);
  CHECK(wind.at(45.0).u_mps == 0.5);  // held after the last point
  double largest_jump = 0.0;
  for (double t = 0.0; t < 30.0; t += 0.01) {
    const GustVelocity g = wind.at(t);
    CHECK(g.u_mps >= -2.0);
    CHECK(g.u_mps <= 1.0);
    largest_jump = std::max(largest_jump, std::fabs(wind.at(t + 0.01).u_mps - g.u_mps));
  }
  // The steepest slope of the join, 15/8 of (3 over 10 s), over 0.01 s: no kink, no step.
  CHECK(largest_jump < 1.875 * 0.3 * 0.01 * 1.001);
  // Zero slope at a control point: the first differences on either side vanish as h^3.
  CHECK(std::fabs(wind.at(10.0 + 1e-3).u_mps - 1.0) < 1e-7);
  CHECK(std::fabs(wind.at(10.0 - 1e-3).u_mps - 1.0) < 1e-7);
  CHECK_THROWS_AS(ControlPointWind({1.0}, {1.0, 2.0}, 10.0), InputError);
  CHECK_THROWS_AS(ControlPointWind({}, {}, 10.0), InputError);
  CHECK_THROWS_AS(ControlPointWind({1.0}, {std::nan("")}, 10.0), InputError);
  CHECK_THROWS_AS(ControlPointWind({1.0}, {1.0}, 0.0), InputError);
}

TEST_CASE("falsification: the robustness is the smallest relative margin of the requirement",
          "[falsification]") {
  json d = problem_document("noe_box");
  d["requirement"] = {{"limits", {"pitch_deg.max", "max_total_error_m"}}};
  const FalsificationProblem p = falsification_problem_from_json(d, problem_folder() / "r.json");
  SpecificationEvaluation e;
  auto margin = [](const char* limit, double relative) {
    LimitMargin m;
    m.limit = limit;
    m.relative_margin = relative;
    return m;
  };
  e.margins = {margin("elevator_deg.min", -3.0), margin("pitch_deg.max", 0.4),
               margin("max_total_error_m", 0.25)};
  CHECK(requirement_robustness(p, e) == 0.25);  // the elevator is not in the requirement
  e.verdict = Verdict::diverged;
  CHECK(requirement_robustness(p, e) == -1.0);
  e.margins[1].relative_margin = -4.0;
  CHECK(requirement_robustness(p, e) == -4.0);
  const FalsificationProblem all =
      falsification_problem_from_json(problem_document("noe_box"), problem_folder() / "a.json");
  e.verdict = Verdict::fail;
  CHECK(requirement_robustness(all, e) == -4.0);
}

TEST_CASE("falsification known answer: the NOE box's grid violates, and every falsifier finds it",
          "[falsification]") {
  json d = problem_document("noe_box");
  d["grid"] = {4, 4};
  const auto box = std::make_shared<const FalsificationProblem>(
      falsification_problem_from_json(d, problem_folder() / "box.json"));
  const FalsificationObjective objective(box, registered_controller("feedforward_feedback"));
  std::size_t violating = 0;
  double lowest = 1e9;
  for (const auto& input : grid_inputs(*box)) {
    const double r = objective.robustness(input);
    violating += r < 0.0 ? 1 : 0;
    lowest = std::min(lowest, r);
  }
  CHECK(grid_inputs(*box).size() == 16);
  REQUIRE(violating > 0);
  for (const std::string& falsifier : FalsifierRegistry::instance().names()) {
    std::size_t falsified = 0;
    for (std::uint64_t seed = 0; seed < 5; ++seed) {
      const FalsificationRun run = falsify(objective, falsifier, 30, seed);
      CHECK(run.samples.size() <= 30);
      if (run.falsified) {
        ++falsified;
        CHECK(run.outcome.robustness < 0.0);
        CHECK(run.outcome.robustness == run.samples.back().robustness);
        CHECK(run.input == run.samples.back().input);
      }
    }
    INFO(falsifier);
    CHECK(falsified >= 4);
  }
}

TEST_CASE("falsification known answer: no falsifier and no seed violates the gentle NOE box",
          "[falsification]") {
  const auto gentle = std::make_shared<const FalsificationProblem>(
      read_falsification_problem(problem_file("noe_gentle")));
  const FalsificationObjective objective(gentle, registered_controller("feedforward_feedback"));
  for (const std::string& falsifier : FalsifierRegistry::instance().names()) {
    for (std::uint64_t seed = 0; seed < 3; ++seed) {
      const FalsificationRun run = falsify(objective, falsifier, 12, seed);
      INFO(falsifier << " seed " << seed);
      CHECK_FALSE(run.falsified);
      CHECK(run.samples.size() == 12);
      CHECK(run.outcome.robustness > 0.05);
    }
  }
}

TEST_CASE("falsification validator: accepts the results as written, rejects each tampering",
          "[falsification]") {
  const TemporaryFolder scratch;
  const fs::path out = scratch / "campaign";
  run_campaign(small_settings(), out);
  const FalsificationVerification clean = verify_falsification_results(out / "results.csv", 2);
  CHECK(clean.accepted());
  CHECK(clean.rows == 8);
  CHECK(clean.reflown == 8);
  CHECK(clean.falsifying >= 2);  // noe_box falsifies at once for most inputs

  const std::vector<std::string> lines = lines_of(out / "results.csv");
  const std::vector<std::string> header = cells_of(lines[0]);
  auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  // Row 2 is noe_box's first (falsified), the last row noe_gentle's (not falsified).
  auto tampered = [&](std::size_t row, auto change) {
    std::vector<std::string> edited = lines;
    std::vector<std::string> cells = cells_of(edited[row]);
    change(cells);
    edited[row] = joined(cells);
    write_lines(out / "results.csv", edited);
    const FalsificationVerification v = verify_falsification_results(out / "results.csv", 2);
    write_lines(out / "results.csv", lines);
    return v;
  };
  REQUIRE(cells_of(lines[1])[column("falsified")] == "1");
  REQUIRE(cells_of(lines.back())[column("falsified")] == "0");
  const std::size_t last = lines.size() - 1;

  const auto changed = tampered(last, [&](auto& c) {
    const double r = std::stod(c[column("robustness")]);
    c[column("robustness")] = fmt::format("{:.17g}", r + 0.01);
  });
  REQUIRE(changed.disagreements.size() == 1);
  CHECK(changed.disagreements[0].field == "robustness");
  CHECK(changed.disagreements[0].line == last + 1);

  const auto flipped = tampered(1, [&](auto& c) { c[column("falsified")] = "0"; });
  REQUIRE_FALSE(flipped.accepted());
  CHECK(flipped.disagreements[0].field == "falsified");

  // Both flipped together: the sign of the re-flown robustness disagrees.
  const auto sign = tampered(last, [&](auto& c) {
    c[column("falsified")] = "1";
    c[column("robustness")] = "-" + c[column("robustness")];
    c[column("best_robustness")] = c[column("robustness")];
  });
  REQUIRE(sign.disagreements.size() == 1);
  CHECK(sign.disagreements[0].field == "robustness");

  const auto outside = tampered(last, [&](auto& c) { c[column("input")] = "[1200 100]"; });
  REQUIRE(outside.disagreements.size() == 1);
  CHECK(outside.disagreements[0].field == "input");

  const auto over = tampered(last, [&](auto& c) { c[column("simulations")] = "5"; });
  REQUIRE(over.disagreements.size() == 1);
  CHECK(over.disagreements[0].field == "simulations");
  CHECK(over.disagreements[0].reason.find("over the budget of 4") != std::string::npos);
  CHECK(verify_falsification_results(out / "results.csv", 1).accepted());
}

TEST_CASE("falsification campaign: two shards merged are the whole run", "[falsification]") {
  const TemporaryFolder scratch;
  const CampaignSettings settings = small_settings();
  run_campaign(settings, scratch / "whole");
  const FalsificationCampaign campaign(settings);
  std::vector<fs::path> shards;
  for (std::size_t i = 0; i < 2; ++i) {
    SweepOptions options;
    options.shard = Shard{i, 2};
    options.threads = 1;
    options.progress = false;
    const SweepRows rows = run_sweep(campaign, options);
    shards.push_back(scratch / ("shard" + std::to_string(i)));
    commit_sweep_results(campaign, options.shard, rows.rows, shards.back());
  }
  merge_sweep_folders(shards, scratch / "merged", [](const std::string&, const json& s) {
    return std::unique_ptr<SweepStudy>(FalsificationCampaign::from_settings(s));
  });
  // The CPU times differ from run to run; everything else is the same.
  auto without_time = [](const fs::path& file) {
    std::vector<std::string> lines = lines_of(file);
    for (std::string& line : lines) {
      auto cells = cells_of(line);
      cells[3] = "";
      line = joined(cells);
    }
    return lines;
  };
  CHECK(without_time(scratch / "merged" / "results.csv") ==
        without_time(scratch / "whole" / "results.csv"));
  CHECK(test_support::read_text(scratch / "merged" / "grid.csv") ==
        test_support::read_text(scratch / "whole" / "grid.csv"));
}

namespace {

std::string falsify_program() {
  const char* folder = std::getenv("CTOL_TEST_PROGRAMS");
  return std::string(folder != nullptr ? folder : CTOL_BINARY_DIR) + "/falsify";
}

// Every file under `folder` with its bytes.
std::vector<std::pair<std::string, std::string>> contents(const fs::path& folder) {
  std::vector<std::pair<std::string, std::string>> files;
  for (const auto& entry : fs::recursive_directory_iterator(folder)) {
    if (entry.is_regular_file()) {
      files.emplace_back(entry.path().string(), test_support::read_text(entry.path()));
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

TEST_CASE("falsify program: a bad problem file is one line naming its JSON path, --out untouched",
          "[falsification][experiments]") {
  const TemporaryFolder scratch;
  const fs::path problems = scratch / "problems";
  fs::create_directories(problems);
  json bad = problem_document("noe_box");
  bad["scenario"] = (problem_folder() / "../fig6.json").string();
  bad["inputs"][1]["min"] = 200;
  std::ofstream(problems / "bad.json") << bad.dump(2);
  const fs::path out = scratch / "out";  // a result folder of an earlier run
  REQUIRE(test_support::run_shell(scratch.path(), falsify_program() +
                                                      " --problems noe_box --controllers "
                                                      "naive_inversion --falsifiers random "
                                                      "--budget 1 --repetitions 1 --out " +
                                                      out.string())
              .exit_code == 0);
  const auto before = contents(out);
  const auto run = test_support::run_shell(
      scratch.path(), falsify_program() + " --problem-folder " + problems.string() + " --out " +
                          out.string() + " --budget 2 --repetitions 1");
  INFO(run.stderr_text);
  CHECK(run.exit_code == 1);
  CHECK(std::count(run.stderr_text.begin(), run.stderr_text.end(), '\n') == 1);
  CHECK(run.stderr_text.find("bad.json") != std::string::npos);
  CHECK(run.stderr_text.find("inputs[1].max: must be greater than min") != std::string::npos);
  CHECK(contents(out) == before);
}

TEST_CASE("falsify program: --verify accepts its results, rejects a tampered row, writes nothing",
          "[falsification][experiments]") {
  const TemporaryFolder scratch;
  const fs::path out = scratch / "out";
  const auto made = test_support::run_shell(
      scratch.path(), falsify_program() +
                          " --problems noe_box,noe_gentle --controllers "
                          "feedforward_feedback --falsifiers random --budget 3 "
                          "--repetitions 2 --threads 2 --out " +
                          out.string());
  REQUIRE(made.exit_code == 0);
  const auto before = contents(scratch.path());
  const auto accepted = test_support::run_shell(
      scratch.path(), falsify_program() + " --verify " + (out / "results.csv").string());
  CHECK(accepted.exit_code == 0);
  CHECK(accepted.stdout_text.find("4 rows") != std::string::npos);
  CHECK(accepted.stdout_text.find("0 disagreements") != std::string::npos);
  std::vector<std::string> lines = lines_of(out / "results.csv");
  auto cells = cells_of(lines[1]);
  cells[2] = "4";  // simulations, over the budget of 3
  lines[1] = joined(cells);
  write_lines(out / "results.csv", lines);
  const auto tampered_contents = contents(scratch.path());
  const auto rejected = test_support::run_shell(
      scratch.path(), falsify_program() + " --verify " + (out / "results.csv").string());
  CHECK(rejected.exit_code == 1);
  CHECK(rejected.stdout_text.find("line 2: simulations: 4 is over the budget of 3") !=
        std::string::npos);
  CHECK(contents(scratch.path()) == tampered_contents);
  CHECK(before.size() == tampered_contents.size());
  const auto refused =
      test_support::run_shell(scratch.path(), falsify_program() + " --verify " +
                                                  (out / "results.csv").string() + " --budget 5");
  CHECK(refused.exit_code == 2);
}
