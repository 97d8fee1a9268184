#include "partial_file.hpp"

#include <algorithm>
#include <cerrno>
#include <optional>
#include <set>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"

namespace ctol {

using nlohmann::json;

namespace {

json partial_header(const SweepStudy& study, const Shard& shard) {
  return {{"ctol_sweep", 1},
          {"study", study.name()},
          {"fingerprint", fingerprint(study)},
          {"shard", to_string(shard)},
          {"cases", study.case_count()}};
}

std::optional<std::size_t> index_of(const json& row) {
  if (!row.is_object()) return std::nullopt;
  const auto it = row.find("index");
  if (it == row.end() || !it->is_number_unsigned()) return std::nullopt;
  return it->get<std::size_t>();
}

std::optional<json> row_of_shard(const std::string& line, const SweepStudy& study,
                                 const Shard& shard) {
  json row;
  try {
    row = parse_json(line, "a row");
  } catch (const InputError&) {
    return std::nullopt;
  }
  const std::optional<std::size_t> index = index_of(row);
  if (!index || *index >= study.case_count() || !shard.contains(*index)) return std::nullopt;
  try {
    // The study's own readers of a row: a field missing or of the wrong type throws here.
    const std::vector<json> one = {row};
    study.table(one);
    study.summary(one);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return row;
}

}  // namespace

PartialFile::PartialFile(const std::filesystem::path& path, const SweepStudy& study,
                         const Shard& shard)
    : path_(path) {
  const std::string header = partial_header(study, shard).dump();
  std::error_code error;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), error);
  bool fresh = true;
  bool rewrite = false;  // a row was dropped or a line cut short: the file is written anew
  if (std::filesystem::exists(std::filesystem::symlink_status(path))) {
    const std::string text = read_regular_file(path, kMaxJsonFileBytes, "partial results file");
    const std::size_t first_end = text.find('\n');
    if (first_end != std::string::npos) {
      fresh = false;
      if (text.substr(0, first_end) != header) {
        throw InputError(fmt::format(
            "{}: partial results of other settings ({}, expected {}); delete it or use another "
            "--out",
            path.string(), text.substr(0, std::min<std::size_t>(first_end, 160)), header));
      }
      std::set<std::size_t> seen;
      std::size_t start = first_end + 1;
      for (; start < text.size();) {
        const std::size_t end = text.find('\n', start);
        if (end == std::string::npos) break;  // cut short by a kill: dropped, run again
        std::string line = text.substr(start, end - start);
        start = end + 1;
        const std::optional<json> row = row_of_shard(line, study, shard);
        if (!row || !seen.insert(*index_of(*row)).second) {
          ++dropped_;  // no row of this shard, or its case twice: it runs again
          continue;
        }
        done_.push_back(std::move(line));
      }
      rewrite = dropped_ > 0 || start < text.size();
    }
  }
  if (fresh || rewrite) {
    std::string text = header + "\n";
    for (const std::string& line : done_) text += line + "\n";
    write_file_atomically(path, text);
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_APPEND | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC);
  struct stat status {};
  if (fd_ < 0 || ::fstat(fd_, &status) != 0 || !S_ISREG(status.st_mode)) {
    if (fd_ >= 0) ::close(fd_);
    throw Error(fmt::format("cannot open the partial results file '{}'", path.string()));
  }
}

PartialFile::~PartialFile() {
  if (fd_ >= 0) ::close(fd_);
}

void PartialFile::append(const std::string& row_line) {
  const std::string line = row_line + "\n";
  std::size_t written = 0;
  while (written < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + written, line.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(fmt::format("cannot write '{}'", path_.string()));
    written += static_cast<std::size_t>(n);
  }
}

std::size_t row_index(const std::string& line) {
  std::optional<std::size_t> index;
  try {
    index = index_of(parse_json(line, "a row"));
  } catch (const InputError&) {
  }
  if (!index) throw InputError(fmt::format("sweep row without an index: {}", line.substr(0, 120)));
  return *index;
}

std::vector<json> rows_from_lines(const std::vector<std::string>& lines, const SweepStudy& study,
                                  const Shard& shard) {
  std::vector<json> rows;
  rows.reserve(lines.size());
  std::set<std::size_t> seen;
  for (const std::string& line : lines) {
    json row;
    try {
      row = parse_json(line, "a row");
    } catch (const InputError&) {
      throw InputError(fmt::format("{}: a row is not JSON: {}", study.name(), line.substr(0, 120)));
    }
    const std::optional<std::size_t> index = index_of(row);
    if (!index) {
      throw InputError(fmt::format("{}: a row has no case index (an unsigned integer): {}",
                                   study.name(), line.substr(0, 120)));
    }
    if (*index >= study.case_count() || !shard.contains(*index) || !seen.insert(*index).second) {
      throw InputError(fmt::format("{}: row of case {} is not expected here (shard {}, {} cases)",
                                   study.name(), *index, to_string(shard), study.case_count()));
    }
    rows.push_back(std::move(row));
  }
  std::sort(rows.begin(), rows.end(), [](const json& a, const json& b) {
    return a["index"].get<std::size_t>() < b["index"].get<std::size_t>();
  });
  return rows;
}

std::vector<std::size_t> pending_cases(const SweepStudy& study, const Shard& shard,
                                       const std::vector<std::string>& done) {
  std::set<std::size_t> finished;
  for (const std::string& line : done) finished.insert(row_index(line));
  std::vector<std::size_t> pending;
  for (std::size_t i = shard.index; i < study.case_count(); i += shard.count) {
    if (!finished.contains(i)) pending.push_back(i);
  }
  return pending;
}

}  // namespace ctol
