#include "ctol/results/results_io.hpp"

#include <cerrno>
#include <cmath>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "system_message.hpp"

namespace ctol {
namespace fs = std::filesystem;
namespace {

void require_finite(const nlohmann::json& node, const std::string& where) {
  if (node.is_number_float() && !std::isfinite(node.get<double>())) {
    throw Error(fmt::format("refusing to write a non-finite number at '{}'", where));
  }
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) require_finite(value, where + "/" + key);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      require_finite(node[i], where + "/" + std::to_string(i));
    }
  }
}

// Output to a file descriptor that remembers the first failure (errno) instead of throwing.
class FileSink {
 public:
  explicit FileSink(int fd) : fd_(fd) {}
  bool write(std::string_view text) {
    while (error_ == 0 && !text.empty()) {
      const ssize_t n = ::write(fd_, text.data(), text.size());
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        error_ = n < 0 ? errno : EIO;
        break;
      }
      text.remove_prefix(static_cast<std::size_t>(n));
    }
    return error_ == 0;
  }
  int error() const { return error_; }

 private:
  int fd_;
  int error_ = 0;
};

// A target a rename may replace: absent, or a regular file that is no symbolic link.
void require_replaceable_file(const fs::path& path) {
  struct stat status {};
  if (::lstat(path.c_str(), &status) != 0) {
    if (errno == ENOENT) return;
    throw Error(fmt::format("cannot write '{}': {}", path.string(), system_message(errno)));
  }
  if (S_ISLNK(status.st_mode)) {
    throw InputError(
        fmt::format("refusing to write '{}': it is a symbolic link (name the file it points to)",
                    path.string()));
  }
  if (!S_ISREG(status.st_mode)) {
    throw InputError(
        fmt::format("refusing to write '{}': it exists and is not a regular file", path.string()));
  }
}

// Writes through `fill` to a temporary beside `path`, then renames it into place.
template <class Fill>
void write_via_temporary(const fs::path& path, Fill fill) {
  require_replaceable_file(path);
  std::error_code error;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), error);
  if (error) {
    throw Error(
        fmt::format("cannot create folder '{}': {}", path.parent_path().string(), error.message()));
  }
  // The process id keeps two programs writing the same target from sharing a temporary; one
  // left by a dead process of the same id is removed (unlink never follows a link).
  const fs::path temporary = path.string() + fmt::format(".tmp{}", static_cast<long>(::getpid()));
  ::unlink(temporary.c_str());
  const int fd =
      ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0666);
  if (fd < 0) {
    throw Error(fmt::format("cannot write '{}': {}", temporary.string(), system_message(errno)));
  }
  FileSink sink(fd);
  fill(sink);
  const int cause = sink.error() != 0 ? sink.error() : (::close(fd) != 0 ? errno : 0);
  if (sink.error() != 0) ::close(fd);
  if (cause != 0) {
    ::unlink(temporary.c_str());
    throw Error(fmt::format("cannot write '{}': {}", temporary.string(), system_message(cause)));
  }
  fs::rename(temporary, path, error);
  if (error) {
    ::unlink(temporary.c_str());
    throw Error(fmt::format("cannot rename '{}' to '{}': {}", temporary.string(), path.string(),
                            error.message()));
  }
}

}  // namespace

void write_file_atomically(const fs::path& path, std::string_view content) {
  write_via_temporary(path, [&](FileSink& out) { out.write(content); });
}

void write_json(const fs::path& path, const nlohmann::json& document) {
  require_finite(document, "");
  write_file_atomically(path, document.dump(2) + "\n");
}

CsvTable::CsvTable(std::vector<std::string> columns) : columns_(std::move(columns)) {}

void CsvTable::add_row(const std::vector<double>& row) {
  if (row.size() != columns_.size()) {
    throw Error(fmt::format("CSV row has {} values for {} columns", row.size(), columns_.size()));
  }
  rows_.push_back(row);
}

namespace {

void append_row(std::string& text, const std::vector<double>& row) {
  for (std::size_t i = 0; i < row.size(); ++i) {
    // {} is the shortest text that reads back as the same double.
    if (i > 0) text.push_back(',');
    fmt::format_to(std::back_inserter(text), "{}", row[i]);
  }
  text.push_back('\n');
}

}  // namespace

std::string CsvTable::to_string() const {
  std::string text = fmt::format("{}\n", fmt::join(columns_, ","));
  text.reserve(text.size() + rows_.size() * columns_.size() * 24);
  for (const auto& row : rows_) append_row(text, row);
  return text;
}

void CsvTable::write(const fs::path& path) const {
  // In chunks, so a long run does not hold its whole CSV text in memory as well as its rows.
  write_via_temporary(path, [&](FileSink& out) {
    std::string text = fmt::format("{}\n", fmt::join(columns_, ","));
    for (const auto& row : rows_) {
      append_row(text, row);
      if (text.size() > (1u << 20)) {
        if (!out.write(text)) return;
        text.clear();
      }
    }
    out.write(text);
  });
}

std::string read_regular_file(const fs::path& path, std::size_t max_bytes, std::string_view what) {
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of waiting for one.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(
        fmt::format("cannot open {} '{}': {}", what, path.string(), system_message(errno)));
  }
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(fd);
    throw InputError(fmt::format("{} '{}' is not a regular file", what, path.string()));
  }
  // At most one byte past the cap, whatever size the file claims.
  std::string text;
  char buffer[1 << 16];
  while (text.size() <= max_bytes) {
    const ssize_t n = ::read(fd, buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int cause = errno;
      ::close(fd);
      throw InputError(
          fmt::format("cannot read {} '{}': {}", what, path.string(), system_message(cause)));
    }
    if (n == 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fd);
  if (text.size() > max_bytes) {
    const std::string cap =
        max_bytes % (std::size_t{1} << 30) == 0   ? fmt::format("{} GiB", max_bytes >> 30)
        : max_bytes % (std::size_t{1} << 20) == 0 ? fmt::format("{} MiB", max_bytes >> 20)
                                                  : fmt::format("{} bytes", max_bytes);
    throw InputError(fmt::format("{} '{}' is larger than {}; not read", what, path.string(), cap));
  }
  return text;
}

nlohmann::json parse_json(std::string_view text, std::string_view what) {
  if (text.find('\0') != std::string_view::npos) {
    throw InputError(fmt::format("{} is not valid JSON: it holds a NUL byte", what));
  }
  // The parser itself keeps its own stack, but the walks over a document recurse: refuse the
  // depth before a document exists.
  const auto limit_depth = [](int depth, nlohmann::json::parse_event_t event, nlohmann::json&) {
    if (depth >= kMaxJsonDepth && (event == nlohmann::json::parse_event_t::object_start ||
                                   event == nlohmann::json::parse_event_t::array_start)) {
      throw InputError(fmt::format("nested deeper than {} levels", kMaxJsonDepth));
    }
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), limit_depth);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{} is not valid JSON: {}", what, e.what()));
  } catch (const InputError& e) {
    throw InputError(fmt::format("{} is not valid JSON: {}", what, e.what()));
  }
}

nlohmann::json read_json(const fs::path& path) {
  return parse_json(read_regular_file(path, kMaxJsonFileBytes, "JSON file"),
                    fmt::format("'{}'", path.string()));
}

nlohmann::json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

// ---- health checks -----------------------------------------------------------------------------

namespace {

void check_number(double value, std::string_view what, const std::string& where) {
  if (!std::isfinite(value)) {
    throw HealthCheckError(
        fmt::format("health check failed: {} {} = {} is not finite", what, where, value),
        fmt::format("{} {}", what, where), value);
  }
  if (std::abs(value) >= kSaneMagnitude) {
    throw HealthCheckError(
        fmt::format("health check failed: {} {} = {:.6g} is not below {:g} in magnitude", what,
                    where, value, kSaneMagnitude),
        fmt::format("{} {}", what, where), value);
  }
}

void check_json_numbers(const nlohmann::json& node, std::string_view what,
                        const std::string& where) {
  if (node.is_number()) {
    check_number(node.get<double>(), what, where.empty() ? "/" : where);
  } else if (node.is_object()) {
    for (const auto& [key, value] : node.items())
      check_json_numbers(value, what, where + "/" + key);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      check_json_numbers(node[i], what, where + "/" + std::to_string(i));
    }
  }
}

}  // namespace

void check_numbers_sane(const nlohmann::json& document, std::string_view what) {
  check_json_numbers(document, what, "");
}

void check_numbers_sane(const CsvTable& table, std::string_view what) {
  for (std::size_t r = 0; r < table.rows(); ++r) {
    const std::vector<double>& row = table.data()[r];
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (std::isfinite(row[c]) && std::abs(row[c]) < kSaneMagnitude) continue;
      check_number(row[c], what, fmt::format("row {} column {}", r + 1, table.columns()[c]));
    }
  }
}

void check_at_most(double value, double bound, std::string_view check, std::string_view unit,
                   std::string_view why) {
  if (std::isfinite(value) && value <= bound) return;
  throw HealthCheckError(
      fmt::format("health check failed: {} = {:.3g} {}, above its bound {:g} {} ({})", check, value,
                  unit, bound, unit, why),
      std::string(check), value);
}

}  // namespace ctol
