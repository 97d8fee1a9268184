// `make envelope`: where the paper's methods stop working. A grid of NOE heights and durations
// (default 24 x 24, both log-spaced, H 50-4000 m, T 8-240 s), feedback only and feedforward +
// feedback, ideal and limited actuators; per cell the max total error or the failure class,
// Picard's iterations and contraction ratio, and Newton collocation where Picard fails;
// --inversion picard_then_collocation flies the feedforward runs on collocation's solution there.
// Writes cells.csv, rows.jsonl and metrics.json (docs/studies.md).
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/studies/envelope_study.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

std::string height_text(const json& value) {
  return value.is_null() ? std::string("-") : fmt::format("{:.0f}", value.get<double>());
}

// Per duration, the largest height below which every cell is ok; the cells per class.
void print_boundaries(const json& summary) {
  fmt::print("  largest height (m) below which every cell is ok, per duration:\n");
  fmt::print("  {:>8} {:>10} {:>10} {:>10} {:>10} {:>8} {:>10}\n", "T (s)", "fb ideal",
             "fb limited", "ff ideal", "ff limited", "Picard", "inversion");
  for (const json& row : summary["largest_ok_height_m_per_duration"]) {
    fmt::print("  {:>8.3g} {:>10} {:>10} {:>10} {:>10} {:>8} {:>10}\n",
               row["duration_s"].get<double>(), height_text(row["feedback_only_ideal"]),
               height_text(row["feedback_only_limited"]),
               height_text(row["feedforward_feedback_ideal"]),
               height_text(row["feedforward_feedback_limited"]), height_text(row["picard"]),
               height_text(row["inversion"]));
  }
  for (const auto& [run, counts] : summary["classes"].items()) {
    std::string line;
    for (const auto& [name, n] : counts.items()) {
      if (n.get<int>() > 0) line += fmt::format(" {} {}", name, n.get<int>());
    }
    fmt::print("  {:<30}{}\n", run, line);
  }
  const json& inv = summary["inversions"];
  fmt::print("  Picard converged in {} cells, failed in {}; collocation converged in {} of those\n",
             inv["picard_converged"].get<int>(), inv["picard_failed"].get<int>(),
             inv["collocation_converged_where_picard_failed"].get<int>());
}

// The settings the command line asks for: the smoke grid with --smoke, then every option given
// on the command line (with or without --smoke).
EnvelopeSettings settings_of(const CLI::App& app, bool smoke, const EnvelopeSettings& given,
                             const std::string& grid) {
  EnvelopeSettings s = smoke ? envelope_smoke_settings() : given;
  const auto take = [&](const char* option, double& value, double from) {
    if (app.count(option) > 0) value = from;
  };
  take("--height-min", s.height_min_m, given.height_min_m);
  take("--height-max", s.height_max_m, given.height_max_m);
  take("--duration-min", s.duration_min_s, given.duration_min_s);
  take("--duration-max", s.duration_max_s, given.duration_max_s);
  take("--tail", s.tail_s, given.tail_s);
  s.integrator = given.integrator;
  s.inversion = given.inversion;
  if (!smoke || app.count("--grid") > 0) std::tie(s.heights, s.durations) = parse_grid(grid);
  return s;
}

// What the command line gives, bound to the options of the app by add_options.
struct CommandLine {
  experiments::CommonOptions options;
  experiments::SweepCommandLine sweep;
  std::string grid = "24x24";
  EnvelopeSettings given;
};

// --grid HxT: refused with parse_grid's message.
CLI::Validator grid_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        try {
          parse_grid(text);
          return {};
        } catch (const InputError& e) {
          return e.what();
        }
      },
      "HxT");
}

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "envelope");
  experiments::add_sweep_options(app, line.sweep);
  app.add_option("--grid", line.grid, "heights x durations, e.g. 6x5")
      ->check(grid_validator())
      ->capture_default_str();
  EnvelopeSettings& given = line.given;
  experiments::add_integrator_options(app, given.integrator, true);
  app.add_option("--inversion", given.inversion,
                 "theta* of the feedforward runs: picard (the paper's), collocation, or "
                 "picard_then_collocation (collocation where Picard fails)")
      ->check(CLI::IsMember(inversion_method_names()))
      ->capture_default_str();
  experiments::add_number_option(app, "--height-min", given.height_min_m, "lowest NOE height, m",
                                 0.0, kMaxHeightM, true);
  experiments::add_number_option(app, "--height-max", given.height_max_m, "highest NOE height, m",
                                 0.0, kMaxHeightM, true);
  experiments::add_number_option(app, "--duration-min", given.duration_min_s,
                                 "shortest NOE duration, s", 0.0, kMaxDurationS, true);
  experiments::add_number_option(app, "--duration-max", given.duration_max_s,
                                 "longest NOE duration, s", 0.0, kMaxDurationS, true);
  experiments::add_number_option(app, "--tail", given.tail_s, "simulated after the manoeuvre, s",
                                 0.0, kMaxDurationS);
}

// Throws InputError on a range upside down or a sweep too large.
EnvelopeSettings choose(const CLI::App& app, const CommandLine& line) {
  EnvelopeSettings chosen = settings_of(app, line.options.smoke, line.given, line.grid);
  if (chosen.height_min_m > chosen.height_max_m) {
    throw InputError(fmt::format("--height-min {} is above --height-max {}", chosen.height_min_m,
                                 chosen.height_max_m));
  }
  if (chosen.duration_min_s > chosen.duration_max_s) {
    throw InputError(fmt::format("--duration-min {} is above --duration-max {}",
                                 chosen.duration_min_s, chosen.duration_max_s));
  }
  check_sweep_size(std::uint64_t{chosen.heights} * chosen.durations, line.sweep.shard);
  return chosen;
}

std::unique_ptr<EnvelopeStudy> make_study(const EnvelopeSettings& chosen,
                                          const experiments::CommonOptions& options) {
  EnvelopeSettings settings = chosen;
  settings.aircraft = experiments::load_aircraft(options);
  // The limited runs use the aircraft file's actuator section (the DC-8's when it has none).
  if (settings.aircraft.actuators) settings.limits = actuator_limits(*settings.aircraft.actuators);
  return std::make_unique<EnvelopeStudy>(settings);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Tracking envelope over NOE height x duration", "envelope"};
  CommandLine line;
  add_options(app, line);
  if (const auto code = experiments::parse_sweep_command_line(argc, argv, app, line.sweep)) {
    return *code;
  }
  EnvelopeSettings chosen;
  if (const auto code =
          experiments::check_sweep_command_line("envelope", [&] { chosen = choose(app, line); })) {
    return *code;
  }
  return experiments::run_sweep_program(
      argc, argv, "envelope", line.sweep, line.options.out,
      [&]() -> std::unique_ptr<SweepStudy> { return make_study(chosen, line.options); },
      [](const SweepStudy& study, const SweepRows& rows) {
        print_boundaries(study.summary(rows.rows));
      });
}
