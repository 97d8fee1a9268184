// Results on disk. A result folder is the unit of commit: a run writes every file into a staging
// folder beside its target and, only once the whole run has succeeded, swaps it in for the old
// folder in one step. After any failure, signal or parallel run the target holds one complete
// set of files from one run, never a mix, a half-written file or a stale file of another run.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace ctol {

// Writes `content` to `path` atomically (temporary file + rename); creates parent folders.
// Throws Error with the path on any failure. For single files such as check.json; a program's
// result set goes through ResultFolder.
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

nlohmann::json read_json(const std::filesystem::path& path);

// JSON has no NaN or infinity: a number that is not known (NaN) or not finite is null.
nlohmann::json number_or_null(double x);
// The folder `--out D` of one run. The constructor refuses (InputError) a D that exists and is
// not a result folder (a file, or a folder holding anything a run of the suite did not write),
// removes staging folders left beside D by runs that no longer live (SIGKILL, power loss), and
// creates this run's staging folder `<parent>/.<name>.staging-<pid>-<random>`. The program
// writes every file into it (file()). commit() fsyncs the files and the folder, takes an
// exclusive flock on `<parent>/.<name>.lock`, swaps the staging folder with D
// (renameat2 RENAME_EXCHANGE; a plain rename when D does not exist yet), removes the old set
// and releases the lock. The destructor removes a staging folder that was never committed.
// Parallel runs into one D each commit a whole folder; the last commit wins.
class ResultFolder {
 public:
  explicit ResultFolder(const std::filesystem::path& target, std::string_view program = "");
  ~ResultFolder();
  ResultFolder(const ResultFolder&) = delete;
  ResultFolder& operator=(const ResultFolder&) = delete;

  const std::filesystem::path& target() const { return target_; }
  const std::filesystem::path& staging() const { return staging_; }
  std::filesystem::path file(std::string_view name) const;  // staging() / name
  void commit();

  // Name of the marker file every committed result folder holds.
  static constexpr const char* kMarker = ".ctol-results";

 private:
  std::filesystem::path target_, staging_;
  std::string program_;
  int signal_slot_ = -1;
  bool committed_ = false;
};

// Throws InputError, as the ResultFolder constructor would, when `requested` could not become a
// result folder; for programs that must refuse a bad --out before long work they commit later.
void check_result_folder_target(const std::filesystem::path& requested);

// On SIGTERM, SIGINT and SIGHUP, remove the staging folders of the live ResultFolders (with
// async-signal-safe calls only) and then die of the signal as before. Signals the caller
// ignores stay ignored. Idempotent.
void remove_staging_on_termination_signals();

// ---- health checks: a result that is numerically meaningless is never written --------------

// Above this magnitude a number in a result is taken to mean the computation has lost its
// meaning (no quantity of the suite comes near: positions are below 1e7 m, rates below 1e4).
inline constexpr double kSaneMagnitude = 1e12;

// Every number of `document` is finite and |x| < kSaneMagnitude; otherwise Error
// "health check failed: <what> <pointer> = <value> is not finite / not below 1e+12".
void check_numbers_sane(const nlohmann::json& document, std::string_view what);
void check_numbers_sane(const CsvTable& table, std::string_view what);

// value <= bound (and finite); otherwise Error
// "health check failed: <check> = <value> <unit>, above its bound <bound> <unit> (<why>)".
void check_at_most(double value, double bound, std::string_view check, std::string_view unit,
                   std::string_view why);

}  // namespace ctol
