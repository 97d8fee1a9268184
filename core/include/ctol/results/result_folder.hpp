// A result folder is the unit of commit: a run writes every file into a staging folder beside
// its target and, only once the whole run has succeeded, swaps it in for the old folder in one
// step. After any failure, signal or parallel run the target holds one complete set of files
// from one run, never a mix, a half-written file or a stale file of another run.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace ctol {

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

// The absolute folder `requested` names, "." and ".." resolved ("--out ." is the current folder
// by its name); InputError when it names none (empty, "/"). ResultFolder commits to this path.
std::filesystem::path result_folder_path(const std::filesystem::path& requested);

// Throws InputError, as the ResultFolder constructor would, when `requested` could not become a
// result folder; for programs that must refuse a bad --out before long work they commit later.
void check_result_folder_target(const std::filesystem::path& requested);

// On SIGTERM, SIGINT and SIGHUP, remove the staging folders of the live ResultFolders (with
// async-signal-safe calls only) and then die of the signal as before. Signals the caller
// ignores stay ignored. Idempotent.
void remove_staging_on_termination_signals();

}  // namespace ctol
