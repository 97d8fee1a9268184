// `make preview`: how much preview the feedforward needs. feedforward_feedback_preview with
// Tp log-spaced (default 16 values, 0.05-10 s) beside the noncausal feedforward_feedback, on the
// paper's manoeuvre and on the 500 m / 60 s one, from the printed start, the exact start and an
// early start that flies the whole pre-actuation. Writes preview.csv, rows.jsonl, metrics.json
// and table.md (docs/studies.md).
#include <chrono>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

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

// What the command line gives, bound to the options of the app by add_options.
struct CommandLine {
  experiments::CommonOptions options;
  std::vector<std::filesystem::path> files;
  PreviewStudySettings given;
  unsigned threads = 0;
};

void add_options(CLI::App& app, CommandLine& line) {
  experiments::add_common_options(app, line.options, "preview");
  const std::filesystem::path scenarios = std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios";
  line.files = {scenarios / "fig6.json", scenarios / "noe_500m_60s_ideal.json"};
  app.add_option("--scenario", line.files, "scenario files whose manoeuvres are flown (repeatable)")
      ->check(CLI::ExistingFile)
      ->capture_default_str();
  PreviewStudySettings& given = line.given;
  experiments::add_count_option(app, "--previews", given.previews, "preview times, log-spaced", 2,
                                1000);
  experiments::add_number_option(app, "--preview-min", given.preview_min_s, "shortest Tp, s", 0.0,
                                 1e3, true);
  experiments::add_number_option(app, "--preview-max", given.preview_max_s, "longest Tp, s", 0.0,
                                 1e3, true);
  experiments::add_number_option(app, "--interval", given.interval_s,
                                 "recompute interval, s (at most Tp / 2 is used)", 0.0, 100.0,
                                 true);
  experiments::add_count_option(app, "--threads", line.threads,
                                "worker threads (default: every core)", 1,
                                experiments::kMaxThreads);
}

// The settings with the scenarios loaded; --smoke cuts them down.
PreviewStudySettings settings_of(const CommandLine& line) {
  PreviewStudySettings settings = line.given;
  std::vector<std::filesystem::path> files = line.files;
  experiments::ScenarioOverrides overrides;
  overrides.aircraft_file = line.options.aircraft_file;
  if (line.options.smoke) {
    // One short manoeuvre and two preview times: that the program runs.
    files = {files.front()};
    overrides.noe_duration_s = 20.0;
    settings.previews = 2;
    settings.preview_min_s = 0.2;
    settings.preview_max_s = 1.0;
  }
  for (const auto& file : files) {
    settings.scenarios.push_back(experiments::load_scenario(file, overrides));
  }
  return settings;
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
  const PreviewStudySettings settings = settings_of(line);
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
  return experiments::run_experiment(argc, argv, app, [&] { run_study(line); });
}
