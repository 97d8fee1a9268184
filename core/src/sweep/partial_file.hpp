// Private to the sweep engines (not installed): the restart file of a run, and the rows of its
// lines.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "ctol/sweep/shard.hpp"
#include "ctol/sweep/sweep_study.hpp"

namespace ctol {

// The restart file: first line {"ctol_sweep": 1, "study", "fingerprint", "shard", "cases"},
// then one row per line. Opening it reads the complete rows and drops a line cut short by a
// kill, and any line that is no row of the shard the study can read (no unsigned integer
// "index", an index out of range, of another shard or seen before, a field missing), writing
// the file anew without them; a first line of other settings is refused with one line
// (InputError). What is not a regular file is refused.
class PartialFile {
 public:
  PartialFile(const std::filesystem::path& path, const SweepStudy& study, const Shard& shard);
  ~PartialFile();
  PartialFile(const PartialFile&) = delete;
  PartialFile& operator=(const PartialFile&) = delete;
  // Lines of the rows already done (each a JSON object with "index", no newline).
  const std::vector<std::string>& done() const { return done_; }
  // Appends one row line with a single write(2): not thread-safe, callers serialise.
  void append(const std::string& row_line);
  const std::filesystem::path& path() const { return path_; }
  std::size_t dropped() const { return dropped_; }  // lines that were no row of the shard

 private:
  std::filesystem::path path_;
  std::vector<std::string> done_;
  std::size_t dropped_ = 0;
  int fd_ = -1;
};

// The index of a row line (InputError when it has none).
std::size_t row_index(const std::string& row_line);
// Parses row lines, checks each index is a case of the shard and appears once, sorts by index.
std::vector<nlohmann::json> rows_from_lines(const std::vector<std::string>& lines,
                                            const SweepStudy& study, const Shard& shard);
// The cases of the shard that are not among `done` lines, in increasing order.
std::vector<std::size_t> pending_cases(const SweepStudy& study, const Shard& shard,
                                       const std::vector<std::string>& done);

}  // namespace ctol
