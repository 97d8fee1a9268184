// Results on disk: single files written atomically, CSV tables, JSON, and the health checks a
// result passes before it is written. A program's result set is committed whole through
// ResultFolder (result_folder.hpp, included here).
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/results/result_folder.hpp"

namespace ctol {

// Writes `content` to `path` atomically (temporary file + rename); creates parent folders.
// Throws Error with the path on any failure. For single files such as check.json; a program's
// result set goes through ResultFolder. A `path` that exists and is not a regular file (a
// device, a FIFO, a folder, a socket) or is a symbolic link is refused (InputError) before
// anything is written: a rename would silently replace it, or the file a link points to. The
// temporary beside it is created exclusively and never follows a link.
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
  const std::vector<std::vector<double>>& data() const { return rows_; }
  std::string to_string() const;
  void write(const std::filesystem::path& path) const;  // atomically, streamed

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

// The largest JSON file read_json reads, and the deepest nesting any JSON read by the suite may
// have (its own files nest 6 levels at most): deeper documents are refused before a recursive
// walk over them could exhaust the stack.
inline constexpr std::size_t kMaxJsonFileBytes = std::size_t{1} << 30;
inline constexpr int kMaxJsonDepth = 64;

// At most `max_bytes` of a regular file, opened without blocking (a FIFO with no writer is
// refused, not waited for) and checked to be a regular file; InputError naming `what` and the
// path otherwise (missing, not regular, larger than `max_bytes`).
std::string read_regular_file(const std::filesystem::path& path, std::size_t max_bytes,
                              std::string_view what);

// Parses `text` as one JSON document: InputError naming `what` for a NUL byte anywhere (the
// parser would take it as the end of the text and ignore what follows), nesting deeper than
// kMaxJsonDepth, or invalid JSON.
nlohmann::json parse_json(std::string_view text, std::string_view what);

// read_regular_file (up to kMaxJsonFileBytes) and parse_json: the reader of every JSON file.
nlohmann::json read_json(const std::filesystem::path& path);

// JSON has no NaN or infinity: a number that is not known (NaN) or not finite is null.
nlohmann::json number_or_null(double x);
// ---- health checks: a result that is numerically meaningless is never written --------------

// Above this magnitude a number in a result is taken to mean the computation has lost its
// meaning (no quantity of the suite comes near: positions are below 1e7 m, rates below 1e4).
inline constexpr double kSaneMagnitude = 1e12;

// Every number of `document` is finite and |x| < kSaneMagnitude; otherwise HealthCheckError
// "health check failed: <what> <pointer> = <value> is not finite / not below 1e+12".
void check_numbers_sane(const nlohmann::json& document, std::string_view what);
void check_numbers_sane(const CsvTable& table, std::string_view what);

// value <= bound (and finite); otherwise HealthCheckError
// "health check failed: <check> = <value> <unit>, above its bound <bound> <unit> (<why>)".
void check_at_most(double value, double bound, std::string_view check, std::string_view unit,
                   std::string_view why);

}  // namespace ctol
