// `make ilc`: iterative learning control against the trial number. iterative_learning flies the
// paper's NOE trial after trial on the nominal aircraft and on perturbed aircraft of the
// robustness study's draw (default the first 50 samples at sigma 5, 10 and 20 %), with ideal and
// with limited actuators, from the stable inversion's theta* and from the trim; trials 0..10.
// Writes ilc.csv (one line per case and trial), curves.csv, table.md, rows.jsonl and
// metrics.json (docs/iterative-learning.md). On the sweep engine: --threads, --shard, a restart
// file, the progress line; --only-case K re-runs one case.
#include <cstdint>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/studies/ilc_study.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

std::string metres(const json& value) {
  return value.is_null() ? std::string("-") : fmt::format("{:.4g}", value.get<double>());
}

void print_summary(const json& summary) {
  const std::size_t N = summary["trials"].get<std::size_t>();
  for (const auto& [m, starts] : summary["nominal"].items()) {
    for (const auto& [start, e] : starts.items()) {
      fmt::print(
          "  nominal  {:<8} from {:<16} stable inversion {} m; trial 0 {} m, 1 {} m, {} {} m; "
          "within 1.1x from trial {}\n",
          m, start, metres(e["stable_inversion_max_total_error_m"]),
          metres(e["max_total_error_m"][0]),
          metres(e["max_total_error_m"][std::min<std::size_t>(1, N)]), N,
          metres(e["max_total_error_m"][N]),
          e["first_trial_within_1_1x"].is_null()
              ? std::string("-")
              : std::to_string(e["first_trial_within_1_1x"].get<std::size_t>()));
    }
  }
  for (const json& e : summary["per_sigma"]) {
    const json& last = e["per_trial"][N];
    fmt::print(
        "  sigma {:>3.0f}% {:<8} from {:<16} stable inversion p50 {} m; trial {} p50 {} m, "
        "ratio p50 {}, max {}\n",
        100.0 * e["sigma"].get<double>(), e["actuators"].get<std::string>(),
        e["start"].get<std::string>(), metres(e["stable_inversion_max_total_error_m"]["p50"]), N,
        metres(last["max_total_error_m"]["p50"]), metres(last["ratio_to_stable_inversion"]["p50"]),
        metres(last["ratio_to_stable_inversion"]["max"]));
  }
}

// What the command line gives, bound to the options of the app by add_options.
struct CommandLine {
  experiments::CommonOptions options;
  experiments::SweepCommandLine sweep;
  IlcStudySettings given;
  std::string only_case_text;
};

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "ilc");
  experiments::add_sweep_options(app, line.sweep);
  experiments::add_count_option(app, "--samples", line.given.samples,
                                "perturbed aircraft per sigma (the robustness study's first)", 0,
                                500);
  app.add_option("--sigmas", line.given.sigmas,
                 "sigmas of the perturbed aircraft, each one of the robustness study's 0.05, "
                 "0.1, 0.2")
      ->check(CLI::IsMember({0.05, 0.10, 0.20}))
      ->capture_default_str();
  experiments::add_count_option(app, "--trials", line.given.trials, "trials 0..N", 0, 100);
  experiments::add_number_option(app, "--q-cutoff", line.given.q_cutoff_hz,
                                 "cutoff of the Q filter, Hz", 0.0, 49.0, true);
  experiments::add_number_option(app, "--input-weight", line.given.input_weight,
                                 "norm-optimal weight r (scaled units)", 0.0, 1e6, true);
  experiments::add_number_option(app, "--input-norm-weight", line.given.input_norm_weight,
                                 "weight s of the correction itself (scaled units)", 0.0, 1e6);
  experiments::add_only_case_option(app, line.only_case_text);
}

// The settings the command line asks for: the smoke settings with --smoke, then every option
// given on the command line (with or without --smoke).
IlcStudySettings settings_of(const CLI::App& app, const CommandLine& line) {
  IlcStudySettings s = line.options.smoke ? ilc_smoke_settings() : line.given;
  if (app.count("--samples") > 0) s.samples = line.given.samples;
  if (app.count("--sigmas") > 0) s.sigmas = line.given.sigmas;
  if (app.count("--trials") > 0) s.trials = line.given.trials;
  if (app.count("--q-cutoff") > 0) s.q_cutoff_hz = line.given.q_cutoff_hz;
  if (app.count("--input-weight") > 0) s.input_weight = line.given.input_weight;
  if (app.count("--input-norm-weight") > 0) s.input_norm_weight = line.given.input_norm_weight;
  return s;
}

struct Choice {
  IlcStudySettings settings;
  std::optional<std::size_t> only_case;
};

std::size_t case_count(const IlcStudySettings& s) {
  return (1 + s.sigmas.size() * s.samples) * 4;
}

Choice choose(const CLI::App& app, const CommandLine& line) {
  Choice choice;
  choice.settings = settings_of(app, line);
  const std::size_t cases = case_count(choice.settings);
  if (app.count("--only-case") > 0) {
    choice.only_case =
        static_cast<std::size_t>(parse_count(line.only_case_text, 0, cases - 1, "case"));
  } else {
    check_sweep_size(cases, line.sweep.shard);
  }
  return choice;
}

std::unique_ptr<IlcStudy> make_study(const IlcStudySettings& chosen,
                                     const experiments::CommonOptions& options) {
  IlcStudySettings settings = chosen;
  settings.aircraft = experiments::load_aircraft(options);
  if (settings.aircraft.actuators) settings.limits = actuator_limits(*settings.aircraft.actuators);
  return std::make_unique<IlcStudy>(settings);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Iterative learning control against the trial number", "ilc"};
  CommandLine line;
  add_options(app, line);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, line.sweep)) {
    return *code;
  }
  Choice choice;
  if (const auto code =
          experiments::check_sweep_command_line("ilc", [&] { choice = choose(app, line); })) {
    return *code;
  }
  if (choice.only_case) {
    try {
      const auto study = make_study(choice.settings, line.options);
      fmt::print("{}\n", study->compute_row(*choice.only_case).dump(2));
      return 0;
    } catch (const std::exception& e) {
      experiments::print_error("ilc", e.what());
      return experiments::kRunFailed;
    }
  }
  return experiments::run_sweep_program(
      argc, argv, "ilc", line.sweep, line.options.out,
      [&]() -> std::unique_ptr<SweepStudy> { return make_study(choice.settings, line.options); },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_summary(study.summary(rows.rows));
      });
}
