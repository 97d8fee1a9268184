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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Model-mismatch Monte Carlo on the paper's NOE", "robustness"};
  experiments::CommonOptions options;
  experiments::add_common_options(app, options, "robustness");
  experiments::SweepCommandLine sweep;
  experiments::add_sweep_options(app, sweep);
  RobustnessSettings given;
  experiments::add_integrator_options(app, given.integrator, true);
  experiments::add_count_option(app, "--samples", given.samples, "samples per sigma", 1,
                                kMaxStudyCases);
  experiments::add_count_option(app, "--seed", given.seed, "seed of the factors", 0,
                                std::numeric_limits<std::uint64_t>::max());
  app.add_option("--sigmas", given.sigmas, "sigmas of the lognormal factors, each in (0, 2)")
      ->check(experiments::number_in(0.0, 2.0, true, true))
      ->capture_default_str();
  bool ideal_only = false;
  app.add_flag("--ideal-only", ideal_only, "skip the runs with limited actuators");
  std::string only_case_text;
  experiments::add_only_case_option(app, only_case_text);
  std::vector<std::string> write_aircraft_args;
  app.add_option("--write-aircraft", write_aircraft_args,
                 "K FILE: write the aircraft of case K as an aircraft file")
      ->expected(2);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, sweep)) {
    return *code;
  }
  RobustnessSettings chosen;
  std::optional<std::size_t> only_case, write_case;
  if (const auto code = experiments::check_sweep_command_line("robustness", [&] {
        chosen = settings_of(app, options.smoke, given);
        chosen.limited = !ideal_only;
        const std::uint64_t cases = robustness_case_count(chosen);
        const auto case_number = [&](const std::string& text) {
          return static_cast<std::size_t>(parse_count(text, 0, cases - 1, "case"));
        };
        if (app.count("--only-case") > 0) only_case = case_number(only_case_text);
        if (!write_aircraft_args.empty()) {
          write_case = case_number(write_aircraft_args[0]);
          if (write_aircraft_args[1].empty()) throw InputError("--write-aircraft: FILE is empty");
        }
        if (!only_case && !write_case) check_sweep_size(cases, sweep.shard);
      })) {
    return *code;
  }
  const auto make_study = [&] {
    RobustnessSettings settings = chosen;
    settings.aircraft = experiments::load_aircraft(options);
    // The limited runs use the aircraft file's actuator section (the DC-8's when it has none).
    if (settings.aircraft.actuators)
      settings.limits = actuator_limits(*settings.aircraft.actuators);
    return std::make_unique<RobustnessStudy>(settings);
  };
  if (only_case || write_case) {
    try {
      const auto study = make_study();
      if (write_case) write_aircraft(*study, *write_case, write_aircraft_args[1]);
      if (only_case) fmt::print("{}\n", study->compute_row(*only_case).dump(2));
      return 0;
    } catch (const std::exception& e) {
      experiments::print_error("robustness", e.what());
      return experiments::kRunFailed;
    }
  }
  return experiments::run_sweep_program(
      argc, argv, "robustness", sweep, options.out,
      [&]() -> std::unique_ptr<SweepStudy> { return make_study(); },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_summary(study.summary(rows.rows));
      });
}
