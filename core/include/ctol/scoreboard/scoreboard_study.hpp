// The scoreboard as a sweep study (sweep.hpp): one case per cell, scenario-major, so that the
// board runs on the studies' threads, shards and their merge, restart file, MPI ranks and
// progress line. A case's row is the schema's row with its "index" and the CPU time of its
// scenario's stable inversion; the files are made from the rows alone.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/scoreboard/scoreboard.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

// One cell of the board: indexes into the study's scenarios and methods.
struct ScoreboardCell {
  std::size_t scenario = 0;
  std::size_t method = 0;
};

class ScoreboardStudy final : public SweepStudy {
 public:
  // Every cell of the scenarios and methods `options` chooses. The scenario files are read and
  // checked now (InputError for a bad file or an unknown name); the stable inversion of each is
  // computed once, by the first of its cells that runs, then shared read-only. options.progress
  // is called after each case (one thread at a time); options.threads is the sweep's, not the
  // study's.
  explicit ScoreboardStudy(const ScoreboardOptions& options);
  // Only `cells` of those scenarios (by name, in `folder`) and registered methods: a re-run of
  // the rows of a results file.
  ScoreboardStudy(const std::filesystem::path& folder, std::vector<std::string> scenarios,
                  std::vector<std::string> methods, std::vector<ScoreboardCell> cells);
  // The study that metrics.json's settings record (what a merge needs): it makes the files of
  // rows and reads no scenario; running a case of it is an Error. InputError naming the field
  // for settings that are not a scoreboard's.
  static std::unique_ptr<ScoreboardStudy> from_settings(const nlohmann::json& settings);
  ~ScoreboardStudy() override;
  ScoreboardStudy(const ScoreboardStudy&) = delete;
  ScoreboardStudy& operator=(const ScoreboardStudy&) = delete;

  std::string name() const override { return "scoreboard"; }
  // {"scenario_folder", "scenarios", "methods", "scenario_fingerprints"} and, unless the cells
  // are every scenario x method, "cells" ([scenario, method] index pairs).
  nlohmann::json settings() const override;
  std::size_t case_count() const override { return cells_.size(); }
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "results.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // {"rows", "verdicts": {verdict: count}}.
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  // results.json (with its provenance block), table.md and figure_cells.csv.
  std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& rows) const override;

  // The board of rows sorted by index (every case, or one shard's): a scenario's inversion time
  // is that of its first row present (null when none is). InputError for a row that is not of
  // the schema or not of its cell.
  Scoreboard board(const std::vector<nlohmann::json>& rows) const;

 private:
  struct SharedScenario;  // a scenario read, and its inversion once the first cell needs it
  struct Progress;        // options.progress and the cases done
  ScoreboardStudy();      // no scenario, no cell: from_settings fills it in
  // Reads and checks `files` (in this order: the scenarios' indexes), every one before any run.
  void read_scenarios(const std::vector<std::filesystem::path>& files);

  std::filesystem::path folder_;
  std::vector<std::string> scenarios_, methods_;
  std::vector<ScoreboardCell> cells_;
  std::vector<std::string> fingerprints_;                // of each scenario file's bytes
  std::vector<std::unique_ptr<SharedScenario>> shared_;  // empty: made from settings
  std::unique_ptr<Progress> progress_;
};

}  // namespace ctol
