// `make preview`: how much preview the feedforward needs. feedforward_feedback_preview with
// Tp log-spaced (default 16 values, 0.05-10 s) beside the noncausal feedforward_feedback, on the
// paper's manoeuvre and on the 500 m / 60 s one, from the printed start, the exact start and an
// early start that flies the whole pre-actuation. Writes preview.csv, rows.jsonl, metrics.json
// and table.md (docs/studies.md).
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/inversion/preview_inversion.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/result_folder.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/studies/preview_study.hpp"
#include "experiment_common.hpp"
#include "sweep_cli.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream out(file);
  out << text;
  if (!out) throw Error(fmt::format("cannot write {}", file.string()));
}

void print_summary(const json& summary) {
  for (const json& entry : summary["scenarios"]) {
    fmt::print("  {} (1/lambda_u = {:.3f} s):\n", entry["scenario"].get<std::string>(),
               entry["unstable_time_constant_s"].get<double>());
    for (const std::string& start : preview_starts()) {
      const json& s = entry["starts"][start];
      const auto text = [](const json& v, const char* unit) {
        return v.is_null() ? std::string("-") : fmt::format("{:.3g}{}", v.get<double>(), unit);
      };
      fmt::print("    {:<6} noncausal {:>10}  knee {:>8} ({} time constants)  within 10 %: {}\n",
                 start, text(s["noncausal_max_total_error_m"], " m"), text(s["knee_s"], " s"),
                 text(s["knee_in_time_constants"], ""), text(s["within_10_percent_s"], " s"));
    }
  }
}

// What the command line gives, bound to the options of the app by add_options; `chosen` is what
// check_command_line makes of it.
struct CommandLine {
  experiments::CommonOptions options;
  std::vector<std::filesystem::path> files;
  PreviewStudySettings given;
  unsigned threads = 0;
  PreviewStudySettings chosen;
  std::exception_ptr load_error;  // a scenario file that could not be read: the run's error
};

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "preview");
  const std::filesystem::path scenarios = std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios";
  line.files = {scenarios / "fig6.json", scenarios / "noe_500m_60s_ideal.json"};
  app.add_option("--scenario", line.files,
                 "scenario files whose manoeuvres are flown (repeatable, each name once)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  PreviewStudySettings& given = line.given;
  experiments::add_count_option(app, "--previews", given.previews, "preview times, log-spaced", 2,
                                1000);
  experiments::add_number_option(app, "--preview-min", given.preview_min_s, "shortest Tp, s",
                                 kMinPreviewS, kMaxPreviewS);
  experiments::add_number_option(app, "--preview-max", given.preview_max_s, "longest Tp, s",
                                 kMinPreviewS, kMaxPreviewS);
  experiments::add_number_option(app, "--interval", given.interval_s,
                                 "recompute interval, s (at most Tp / 2 is used)",
                                 kMinPreviewIntervalS, 100.0);
  experiments::add_count_option(app, "--threads", line.threads,
                                "worker threads (default: every core)", 1,
                                experiments::kMaxThreads);
}

// The settings the command line asks for, without the scenarios: with --smoke two preview times
// (0.2 and 1 s), then every option given on the command line (with or without --smoke).
PreviewStudySettings settings_of(const CLI::App& app, const CommandLine& line) {
  PreviewStudySettings s = line.given;
  if (line.options.smoke) {
    if (app.count("--previews") == 0) s.previews = 2;
    if (app.count("--preview-min") == 0) s.preview_min_s = 0.2;
    if (app.count("--preview-max") == 0) s.preview_max_s = 1.0;
  }
  return s;
}

// The scenario files flown: every one given; by default both, or the first alone with --smoke.
std::vector<std::filesystem::path> files_of(const CLI::App& app, const CommandLine& line) {
  if (line.options.smoke && app.count("--scenario") == 0) return {line.files.front()};
  return line.files;
}

// A scenario file as the run flies it: with --smoke a NOE command (and its run) is shortened to
// 20 s, a command of another type is flown as the file has it.
Scenario load(const std::filesystem::path& file, const CommandLine& line) {
  experiments::ScenarioOverrides overrides;
  overrides.aircraft_file = line.options.aircraft_file;
  Scenario scenario = experiments::load_scenario(file, overrides);
  if (!line.options.smoke || scenario.command_type != "noe") return scenario;
  overrides.noe_duration_s = 20.0;
  return experiments::load_scenario(file, overrides);
}

// The checks of the parsed command line that need more than one option, or the scenarios: each
// refused as a bad command line (exit 2). A scenario file that cannot be read is the run's error.
void check_command_line(const CLI::App& app, CommandLine& line) {
  PreviewStudySettings s = settings_of(app, line);
  if (!(s.preview_min_s < s.preview_max_s)) {
    // A value the command line did not give is --smoke's or the default.
    const auto source = [&](const char* option) {
      if (app.count(option) > 0) return "";
      return line.options.smoke ? " (--smoke's)" : " (the default)";
    };
    throw CLI::ValidationError(fmt::format("--preview-min {}{} is not below --preview-max {}{}",
                                           s.preview_min_s, source("--preview-min"),
                                           s.preview_max_s, source("--preview-max")));
  }
  const std::vector<std::filesystem::path> files = files_of(app, line);
  std::set<std::string> names;  // a scenario's name is its file's: rows go by it
  for (const auto& file : files) {
    if (!names.insert(file.stem().string()).second) {
      throw CLI::ValidationError("--scenario",
                                 fmt::format("two files named '{}'", file.stem().string()));
    }
  }
  try {
    for (const auto& file : files) s.scenarios.push_back(load(file, line));
  } catch (...) {
    line.load_error = std::current_exception();
    return;
  }
  try {
    const PreviewStudy study(s);  // the windows of every case within the inversion's limit
  } catch (const InputError& e) {
    throw CLI::ValidationError(e.what());
  } catch (...) {
    line.load_error = std::current_exception();
  }
  line.chosen = std::move(s);
}

// The table, rows.jsonl, table.md and metrics.json, committed to the result folder `out`.
void write_results(const std::filesystem::path& out, const PreviewStudy& study,
                   const SweepRows& rows, const json& summary) {
  ResultFolder folder(out, "preview");
  write_text(folder.file(study.table_file()), study.table(rows.rows));
  std::string lines;
  for (const json& row : rows.rows) lines += row.dump() + "\n";
  write_text(folder.file("rows.jsonl"), lines);
  write_text(folder.file("table.md"), study.markdown(summary));
  write_json(folder.file("metrics.json"), with_provenance({{"study", study.name()},
                                                           {"settings", study.settings()},
                                                           {"summary", summary},
                                                           {"workers", rows.workers},
                                                           {"wall_s", rows.wall_s},
                                                           {"cpu_s", rows.cpu_s}}));
  folder.commit();
}

void run_study(const CommandLine& line) {
  if (line.load_error) std::rethrow_exception(line.load_error);
  const PreviewStudySettings& settings = line.chosen;
  check_result_folder_target(line.options.out);
  const PreviewStudy study(settings);
  fmt::print(stderr, "preview: {} cases ({} scenarios x ({} Tp + noncausal)), 3 starts each\n",
             study.case_count(), settings.scenarios.size(), settings.previews);
  SweepOptions sweep;
  sweep.threads = line.threads;
  const SweepRows rows = run_sweep(study, sweep);
  const json summary = study.summary(rows.rows);
  write_results(line.options.out, study, rows, summary);
  fmt::print("preview: {} cases on {} threads: {:.1f} s wall, {:.1f} s CPU\n", rows.rows.size(),
             rows.workers, rows.wall_s, rows.cpu_s);
  print_summary(summary);
  fmt::print("  wrote {}\n", line.options.out.string());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Max total error against the preview time of the feedforward", "preview"};
  CommandLine line;
  add_options(app, line);
  app.callback([&] { check_command_line(app, line); });
  return experiments::run_experiment(argc, argv, app, [&] { run_study(line); });
}
