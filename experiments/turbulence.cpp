// `make turbulence`: what atmospheric turbulence does to each method. The paper's NOE flown
// through Dryden turbulence (MIL-F-8785C, low altitude, 30 m above ground) of light, moderate
// and severe intensity, 200 seeds each, by every method of the comparison and the integral
// controller. Writes samples.csv, rows.jsonl, metrics.json (percentiles of the max error,
// fractions diverged and beyond the actuator limits) and gusts_<intensity>_seed<k>.csv
// (docs/studies.md); --only-case K re-runs one case.
#include <cstdint>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/model/actuators.hpp"
#include "ctol/studies/turbulence_study.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

std::string metres(const json& value) {
  return value.is_null() ? std::string("failed") : fmt::format("{:.4g}", value.get<double>());
}

void print_summary(const json& summary) {
  if (summary.contains("still_air")) {
    for (const auto& [method, entry] : summary["still_air"].items()) {
      fmt::print("  still air  {:<30} {} m ({})\n", method, metres(entry["max_total_error_m"]),
                 entry["class"].get<std::string>());
    }
  }
  fmt::print("  {:<30} {:>9} {:>10} {:>10} {:>10} {:>9} {:>8}\n", "method", "intensity", "p50 (m)",
             "p90 (m)", "p99 (m)", "diverged", "limits");
  for (const auto& [method, per_intensity] : summary["per_intensity"].items()) {
    for (const json& e : per_intensity) {
      const json& p = e["max_total_error_m"];
      fmt::print("  {:<30} {:>9} {:>10} {:>10} {:>10} {:>8.1f}% {:>7.1f}%\n", method,
                 e["intensity"].get<std::string>(), metres(p["p50"]), metres(p["p90"]),
                 metres(p["p99"]), 100.0 * e["fraction_diverged"].get<double>(),
                 100.0 * e["fraction_beyond_limits"].get<double>());
    }
  }
}

TurbulenceSettings settings_of(const CLI::App& app, bool smoke, const TurbulenceSettings& given) {
  TurbulenceSettings s = smoke ? turbulence_smoke_settings() : given;
  if (app.count("--seeds") > 0) s.seeds = given.seeds;
  if (app.count("--first-seed") > 0) s.first_seed = given.first_seed;
  if (app.count("--height-above-ground") > 0) s.height_above_ground_m = given.height_above_ground_m;
  if (app.count("--rtol") > 0) s.relative_tolerance = given.relative_tolerance;
  s.integrator = given.integrator;
  return s;
}

// What the command line gives, bound to the options of the app by add_options.
struct CommandLine {
  experiments::CommonOptions options;
  experiments::SweepCommandLine sweep;
  TurbulenceSettings given;
  std::string only_case;
};

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "turbulence");
  experiments::add_sweep_options(app, line.sweep);
  TurbulenceSettings& given = line.given;
  experiments::add_integrator_options(app, given.integrator);
  app.add_option("--rtol", given.relative_tolerance, "relative tolerance of the integrator")
      ->check(experiments::number_in(1e-14, 1e-2))
      ->capture_default_str();
  experiments::add_count_option(app, "--seeds", given.seeds, "realisations per intensity", 1,
                                kMaxStudyCases);
  experiments::add_count_option(app, "--first-seed", given.first_seed,
                                "seed of the first realisation", 0,
                                std::numeric_limits<std::uint64_t>::max() - kMaxStudyCases);
  app.add_option("--height-above-ground", given.height_above_ground_m,
                 "height above ground of the turbulence model, m (10-1000 ft)")
      ->check(experiments::number_in(kMinTurbulenceHeightM, kMaxTurbulenceHeightM))
      ->capture_default_str();
  experiments::add_only_case_option(app, line.only_case);
}

// The settings and, with --only-case, the one case to run instead of the sweep.
struct Choice {
  TurbulenceSettings settings;
  std::optional<std::size_t> case_index;
};

// Throws InputError on a case number out of range or a sweep too large.
Choice choose(const CLI::App& app, const CommandLine& line) {
  Choice choice;
  choice.settings = settings_of(app, line.options.smoke, line.given);
  const std::uint64_t cases = turbulence_case_count(choice.settings);
  if (app.count("--only-case") > 0) {
    choice.case_index = static_cast<std::size_t>(parse_count(line.only_case, 0, cases - 1, "case"));
  } else {
    check_sweep_size(cases, line.sweep.shard);
  }
  return choice;
}

std::unique_ptr<TurbulenceStudy> make_study(const TurbulenceSettings& chosen,
                                            const experiments::CommonOptions& options) {
  TurbulenceSettings settings = chosen;
  settings.aircraft = experiments::load_aircraft(options);
  if (settings.aircraft.actuators) {
    settings.limits = actuator_limits(*settings.aircraft.actuators);
  }
  return std::make_unique<TurbulenceStudy>(settings);
}

// --only-case K: the one case, no sweep, no result folder.
int run_one_case(const Choice& choice, const CommandLine& line) {
  try {
    fmt::print("{}\n",
               make_study(choice.settings, line.options)->compute_row(*choice.case_index).dump(2));
    return 0;
  } catch (const std::exception& e) {
    experiments::print_error("turbulence", e.what());
    return experiments::kRunFailed;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Dryden turbulence Monte Carlo on the paper's NOE", "turbulence"};
  CommandLine line;
  add_options(app, line);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, line.sweep)) {
    return *code;
  }
  Choice choice;
  if (const auto code = experiments::check_sweep_command_line(
          "turbulence", [&] { choice = choose(app, line); })) {
    return *code;
  }
  if (choice.case_index) return run_one_case(choice, line);
  return experiments::run_sweep_program(
      argc, argv, "turbulence", line.sweep, line.options.out,
      [&]() -> std::unique_ptr<SweepStudy> { return make_study(choice.settings, line.options); },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_summary(study.summary(rows.rows));
      });
}
