// Results on disk: every file is written to a temporary name beside its target and renamed, so
// a failed run never leaves a half-written file that a figure would plot.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace ctol {

// Writes `content` to `path` atomically (temporary file + rename); creates parent folders.
// Throws Error with the path on any failure.
void write_file_atomically(const std::filesystem::path& path, std::string_view content);

// Pretty-printed JSON (two-space indent), atomically. Non-finite numbers are refused: JSON has
// none, and a NaN in a metric is a bug to report, not to hide as null.
void write_json(const std::filesystem::path& path, const nlohmann::json& document);

// A numeric table with a header row, written as CSV at full double precision.
class CsvTable {
 public:
  explicit CsvTable(std::vector<std::string> columns);
  void add_row(const std::vector<double>& row);
  std::size_t rows() const { return rows_.size(); }
  const std::vector<std::string>& columns() const { return columns_; }
  std::string to_string() const;
  void write(const std::filesystem::path& path) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

nlohmann::json read_json(const std::filesystem::path& path);

}  // namespace ctol
