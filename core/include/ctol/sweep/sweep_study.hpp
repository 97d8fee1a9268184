// A study a sweep runs: a fixed list of cases and the row of each, and the fingerprint that ties
// a set of rows to the settings that made them.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/sweep/shard.hpp"

namespace ctol {

// A study: a fixed list of cases, the row of each (a JSON object with "index"), and the files a
// set of rows makes. Everything is computed from the rows alone, so a merge of shards writes
// the same bytes as one run.
class SweepStudy {
 public:
  virtual ~SweepStudy() = default;
  virtual std::string name() const = 0;         // "envelope", "robustness"
  virtual nlohmann::json settings() const = 0;  // all the rows depend on
  virtual std::size_t case_count() const = 0;
  // Runs one case and gives its row; called from several threads at once, so it shares only
  // const data.
  virtual nlohmann::json compute_row(std::size_t index) const = 0;
  virtual std::string table_file() const = 0;  // e.g. "cells.csv"
  // From rows sorted by index (all cases, or one shard's): the CSV and the summary.
  virtual std::string table(const std::vector<nlohmann::json>& rows) const = 0;
  virtual nlohmann::json summary(const std::vector<nlohmann::json>& rows) const = 0;
  // Further files of the results (name, text), made from the settings and the rows alone.
  virtual std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& /*rows*/) const {
    return {};
  }
};

// Builds a study from what metrics.json records of it (name, settings).
using StudyFactory = std::function<std::unique_ptr<SweepStudy>(const std::string& name,
                                                               const nlohmann::json& settings)>;

// 16 hex digits: FNV-1a 64 of the study's name and settings (compact JSON, sorted keys).
std::string fingerprint(const SweepStudy& study);
// The same of the study's fingerprint and the shard "I/N": what a shard folder's metrics.json
// records of its shard, so that an edited index or count is found.
std::string fingerprint(const SweepStudy& study, const Shard& shard);

}  // namespace ctol
