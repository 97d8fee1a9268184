// `make falsify`: every falsification problem (scenarios/falsification/*.json) with every
// controller of the campaign and every registered falsifier, 10 repetitions of 300 simulations
// each (docs/falsification.md). Writes results.csv (ARCH-COMP's columns first), summary.csv,
// table.md, convergence.csv, grid.csv, rows.jsonl and metrics.json. `--verify FILE` re-flies a
// results.csv and writes nothing.
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsification_campaign.hpp"
#include "ctol/falsification/falsification_verify.hpp"
#include "ctol/sweep/option_values.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

struct CommandLine {
  std::filesystem::path out = std::filesystem::path(CTOL_RESULTS_DIR) / "falsification";
  std::filesystem::path problem_folder =
      std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios" / "falsification";
  std::string problems, controllers, falsifiers;
  std::size_t repetitions = 10;
  std::uint64_t first_seed = 0;
  std::size_t budget = 300;
  std::filesystem::path verify;
  bool list_falsifiers = false;
  bool smoke = false;
  experiments::SweepCommandLine sweep;
};

void add_options(CLI::App& app, CommandLine& line) {
  app.add_option("--out", line.out, "result folder, replaced as a whole when the run succeeds")
      ->capture_default_str();
  app.add_option("--problem-folder", line.problem_folder, "the falsification problems (*.json)")
      ->capture_default_str();
  app.add_option("--problems", line.problems,
                 "only these problems (file names without .json, comma-separated)");
  app.add_option("--controllers", line.controllers,
                 "these registered controllers (comma-separated; default: every one but "
                 "feedforward_feedback_preview)");
  app.add_option("--falsifiers", line.falsifiers,
                 "these registered falsifiers (comma-separated; default: every one)");
  experiments::add_count_option(app, "--repetitions", line.repetitions,
                                "repetitions (seeds) of each falsifier", 1, 1000);
  experiments::add_count_option(app, "--first-seed", line.first_seed,
                                "seed of the first repetition", 0,
                                std::numeric_limits<std::uint32_t>::max());
  experiments::add_count_option(app, "--budget", line.budget, "simulations a repetition may spend",
                                1, 100000);
  app.add_option("--verify", line.verify,
                 "re-fly every row of a results.csv (its campaign from the metrics.json beside "
                 "it), report each disagreement (exit 1 when any); writes nothing. Takes "
                 "--threads alone");
  app.add_flag("--smoke", line.smoke,
               "a short campaign, to check that the program runs: 2 repetitions of 3 simulations, "
               "the paper's controller, no grid (the options given still apply)");
  app.add_flag("--list-falsifiers", line.list_falsifiers,
               "print every registered falsifier with its parameters, and exit");
  experiments::add_sweep_options(app, line.sweep);
}

std::vector<std::filesystem::path> problem_files(const CommandLine& line) {
  std::vector<std::filesystem::path> files;
  if (!line.problems.empty()) {
    for (const std::string& name : parse_name_list(line.problems, "--problems")) {
      files.push_back(line.problem_folder / (name + ".json"));
    }
    return files;
  }
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(line.problem_folder, error)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  if (error || files.empty()) {
    throw InputError(fmt::format("--problem-folder '{}': no problem file (*.json) there",
                                 line.problem_folder.string()));
  }
  std::sort(files.begin(), files.end());
  return files;
}

CampaignSettings settings_of(const CLI::App& app, const CommandLine& line) {
  CampaignSettings s;
  s.problem_files = problem_files(line);
  s.controllers = line.controllers.empty() ? default_campaign_controllers()
                                           : parse_name_list(line.controllers, "--controllers");
  s.falsifiers = line.falsifiers.empty() ? FalsifierRegistry::instance().names()
                                         : parse_name_list(line.falsifiers, "--falsifiers");
  s.repetitions = line.repetitions;
  s.first_seed = line.first_seed;
  s.budget = line.budget;
  if (line.smoke) {
    if (app.count("--controllers") == 0) s.controllers = {"feedforward_feedback"};
    if (app.count("--repetitions") == 0) s.repetitions = 2;
    if (app.count("--budget") == 0) s.budget = 3;
    s.grids = false;
  }
  return s;
}

void print_summary(const json& summary) {
  fmt::print("  {:<24} {:<30} {:<16} {:>9} {:>12} {:>14}\n", "problem", "controller", "falsifier",
             "falsified", "median sims", "median best r");
  for (const json& g : summary["groups"]) {
    const auto number = [](const json& x) {
      return x.is_null() ? std::string("-") : fmt::format("{:.4g}", x.get<double>());
    };
    fmt::print("  {:<24} {:<30} {:<16} {:>6}/{:<2} {:>12} {:>14}\n",
               g["property"].get<std::string>(), g["controller"].get<std::string>(),
               g["falsifier"].get<std::string>(), g["falsified"].get<std::size_t>(),
               g["repetitions"].get<std::size_t>(), number(g["median_simulations"]),
               number(g["median_best_robustness"]));
  }
}

int run_verify(const CommandLine& line) {
  try {
    const FalsificationVerification v =
        verify_falsification_results(line.verify, line.sweep.threads);
    for (const RowDisagreement& d : v.disagreements) {
      fmt::print("falsify: {}: line {}: {}: {}\n", line.verify.string(), d.line, d.field,
                 experiments::one_line(d.reason));
    }
    fmt::print("falsify: {} rows ({} falsifying), {} re-flown, {} disagreements\n", v.rows,
               v.falsifying, v.reflown, v.disagreements.size());
    return v.accepted() ? 0 : experiments::kRunFailed;
  } catch (const std::exception& e) {
    experiments::print_error("falsify", e.what());
    return experiments::kRunFailed;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Falsification: every problem x controller x falsifier, repeated from seeds",
               "falsify"};
  CommandLine line;
  add_options(app, line);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, line.sweep)) {
    return *code;
  }
  if (line.list_falsifiers) {
    fmt::print("{}", describe_registry(FalsifierRegistry::instance()));
    return 0;
  }
  if (!line.verify.empty()) {
    for (const char* other :
         {"--out", "--problem-folder", "--problems", "--controllers", "--falsifiers",
          "--repetitions", "--first-seed", "--budget", "--shard", "--mpi", "--pin", "--smoke"}) {
      if (app.count(other) > 0) {
        experiments::print_error("falsify",
                                 fmt::format("--verify takes --threads alone, not {}", other));
        return experiments::kBadCommandLine;
      }
    }
    return run_verify(line);
  }
  CampaignSettings settings;
  if (const auto code = experiments::check_sweep_command_line(
          "falsify", [&] { settings = settings_of(app, line); })) {
    return *code;
  }
  return experiments::run_sweep_program(
      argc, argv, "falsify", line.sweep, line.out,
      [&]() -> std::unique_ptr<SweepStudy> {
        return std::make_unique<FalsificationCampaign>(settings);
      },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_summary(study.summary(rows.rows));
      });
}
