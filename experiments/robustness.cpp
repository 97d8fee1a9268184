// `make robustness`: what model error does to the paper's result. The true aircraft's CL_alpha,
// CL0, CD0, Cm_alpha, Cm_q, Cm_alphadot, CL_delta_e and Cm_delta_e each get their own lognormal
// factor exp(sigma z), sigma 5, 10 and 20 %, 500 samples each from a fixed seed; feedback only
// and feedforward + feedback stay designed on the nominal model. Writes samples.csv, rows.jsonl
// and metrics.json (percentiles of the max error, fraction diverged); --only-case K re-runs
// one case, --write-aircraft K FILE writes its aircraft (docs/studies.md).
#include <cstdint>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/model/actuators.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

std::string metres(const json& value) {
  return value.is_null() ? std::string("failed") : fmt::format("{:.4g}", value.get<double>());
}

void print_summary(const json& summary) {
  if (summary.contains("nominal")) {
    for (const auto& [run, entry] : summary["nominal"].items()) {
      fmt::print("  nominal aircraft  {:<30} {} m ({})\n", run, metres(entry["max_total_error_m"]),
                 entry["class"].get<std::string>());
    }
  }
  fmt::print("  {:<30} {:>6} {:>10} {:>10} {:>10} {:>10}\n", "run", "sigma", "p50 (m)", "p90 (m)",
             "p99 (m)", "diverged");
  for (const auto& [run, per_sigma] : summary["per_sigma"].items()) {
    for (const json& e : per_sigma) {
      const json& p = e["max_total_error_m"];
      fmt::print("  {:<30} {:>5.0f}% {:>10} {:>10} {:>10} {:>9.1f}%\n", run,
                 100.0 * e["sigma"].get<double>(), metres(p["p50"]), metres(p["p90"]),
                 metres(p["p99"]), 100.0 * e["fraction_diverged"].get<double>());
    }
  }
}

// --write-aircraft K FILE: the perturbed aircraft as an aircraft file, checked to read back.
void write_aircraft(const RobustnessStudy& study, std::size_t index, const std::string& file) {
  const AircraftData aircraft = study.aircraft_of(index);
  write_json(file, to_json(aircraft));
  const AircraftData back = read_aircraft_file(file);
  if (to_json(back) != to_json(aircraft)) {
    throw Error(fmt::format("'{}' does not read back as the aircraft written", file));
  }
  fmt::print("robustness: case {} ({}) written to {}\n", index, aircraft.name, file);
}

// The settings the command line asks for: the smoke settings with --smoke, then every option
// given on the command line (with or without --smoke).
RobustnessSettings settings_of(const CLI::App& app, bool smoke, const RobustnessSettings& given) {
  RobustnessSettings s = smoke ? robustness_smoke_settings() : given;
  if (app.count("--samples") > 0) s.samples = given.samples;
  if (app.count("--seed") > 0) s.seed = given.seed;
  if (app.count("--sigmas") > 0) s.sigmas = given.sigmas;
  s.integrator = given.integrator;
  return s;
}

// What the command line gives, bound to the options of the app by add_options.
struct CommandLine {
  experiments::CommonOptions options;
  experiments::SweepCommandLine sweep;
  RobustnessSettings given;
  bool ideal_only = false;
  std::string only_case_text;
  std::vector<std::string> write_aircraft_args;
};

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "robustness");
  experiments::add_sweep_options(app, line.sweep);
  experiments::add_integrator_options(app, line.given.integrator, true);
  experiments::add_count_option(app, "--samples", line.given.samples, "samples per sigma", 1,
                                kMaxStudyCases);
  experiments::add_count_option(app, "--seed", line.given.seed, "seed of the factors", 0,
                                std::numeric_limits<std::uint64_t>::max());
  app.add_option("--sigmas", line.given.sigmas, "sigmas of the lognormal factors, each in (0, 2)")
      ->check(experiments::number_in(0.0, 2.0, true, true))
      ->capture_default_str();
  app.add_flag("--ideal-only", line.ideal_only, "skip the runs with limited actuators");
  experiments::add_only_case_option(app, line.only_case_text);
  app.add_option("--write-aircraft", line.write_aircraft_args,
                 "K FILE: write the aircraft of case K as an aircraft file")
      ->expected(2);
}

// The settings and, with --only-case or --write-aircraft, the one case to run instead of the
// sweep.
struct Choice {
  RobustnessSettings settings;
  std::optional<std::size_t> only_case, write_case;
};

// Throws InputError on a case number out of range, an empty FILE or a sweep too large.
Choice choose(const CLI::App& app, const CommandLine& line) {
  Choice choice;
  choice.settings = settings_of(app, line.options.smoke, line.given);
  choice.settings.limited = !line.ideal_only;
  const std::uint64_t cases = robustness_case_count(choice.settings);
  const auto case_number = [&](const std::string& text) {
    return static_cast<std::size_t>(parse_count(text, 0, cases - 1, "case"));
  };
  if (app.count("--only-case") > 0) choice.only_case = case_number(line.only_case_text);
  if (!line.write_aircraft_args.empty()) {
    choice.write_case = case_number(line.write_aircraft_args[0]);
    if (line.write_aircraft_args[1].empty()) throw InputError("--write-aircraft: FILE is empty");
  }
  if (!choice.only_case && !choice.write_case) check_sweep_size(cases, line.sweep.shard);
  return choice;
}

std::unique_ptr<RobustnessStudy> make_study(const RobustnessSettings& chosen,
                                            const experiments::CommonOptions& options) {
  RobustnessSettings settings = chosen;
  settings.aircraft = experiments::load_aircraft(options);
  // The limited runs use the aircraft file's actuator section (the DC-8's when it has none).
  if (settings.aircraft.actuators) settings.limits = actuator_limits(*settings.aircraft.actuators);
  return std::make_unique<RobustnessStudy>(settings);
}

// --only-case and --write-aircraft: the one case, no sweep, no result folder.
int run_one_case(const Choice& choice, const CommandLine& line) {
  try {
    const auto study = make_study(choice.settings, line.options);
    if (choice.write_case) write_aircraft(*study, *choice.write_case, line.write_aircraft_args[1]);
    if (choice.only_case) fmt::print("{}\n", study->compute_row(*choice.only_case).dump(2));
    return 0;
  } catch (const std::exception& e) {
    experiments::print_error("robustness", e.what());
    return experiments::kRunFailed;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Model-mismatch Monte Carlo on the paper's NOE", "robustness"};
  CommandLine line;
  add_options(app, line);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, line.sweep)) {
    return *code;
  }
  Choice choice;
  if (const auto code = experiments::check_sweep_command_line(
          "robustness", [&] { choice = choose(app, line); })) {
    return *code;
  }
  if (choice.only_case || choice.write_case) return run_one_case(choice, line);
  return experiments::run_sweep_program(
      argc, argv, "robustness", line.sweep, line.options.out,
      [&]() -> std::unique_ptr<SweepStudy> { return make_study(choice.settings, line.options); },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_summary(study.summary(rows.rows));
      });
}
