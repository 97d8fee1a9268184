#include "ctol/results/results_io.hpp"

#include <cerrno>
#include <cmath>
#include <set>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/input_text.hpp"
#include "ctol/results/strict_json.hpp"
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
  const std::string shown = quoted_excerpt(path.string(), kMaxQuotedPathChars);
  // O_NONBLOCK: opening a FIFO with no writer returns at once instead of waiting for one.
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(fmt::format("cannot open {} {}: {}", what, shown, system_message(errno)));
  }
  struct stat status {};
  if (::fstat(fd, &status) != 0 || !S_ISREG(status.st_mode)) {
    ::close(fd);
    throw InputError(fmt::format("{} {} is not a regular file", what, shown));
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
      throw InputError(fmt::format("cannot read {} {}: {}", what, shown, system_message(cause)));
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
    throw InputError(fmt::format("{} {} is larger than {}; not read", what, shown, cap));
  }
  return text;
}

namespace {

// One open object or array of the document being built, and where it sits in its parent.
struct OpenContainer {
  nlohmann::json* value;
  std::string segment;  // its key in the parent object, or its index in the parent array
  bool in_array = false;
  std::set<std::string> keys{};
  std::string pending_key{};  // the key whose value comes next
};

// A DOM builder that refuses what nlohmann's own accepts silently (a key given twice: the last
// wins) and names the place of every fault.
class StrictJsonBuilder : public nlohmann::json_sax<nlohmann::json> {
 public:
  explicit StrictJsonBuilder(int max_depth) : max_depth_(max_depth) {}
  nlohmann::json document;
  std::string error, pointer, dotted;  // the first fault; empty while the text is valid

  bool null() override { return add(nullptr); }
  bool boolean(bool value) override { return add(value); }
  bool number_integer(number_integer_t value) override { return add(value); }
  bool number_unsigned(number_unsigned_t value) override { return add(value); }
  bool number_float(number_float_t value, const string_t&) override { return add(value); }
  bool string(string_t& value) override {
    if (value.find('\0') != std::string::npos) return fail("a string holds a NUL (\\u0000)", true);
    return add(std::move(value));
  }
  bool binary(binary_t&) override { return fail("binary values are not JSON", true); }
  bool start_object(std::size_t) override { return open(nlohmann::json::object()); }
  bool start_array(std::size_t) override { return open(nlohmann::json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& name) override {
    if (name.find('\0') != std::string::npos) return fail("a key holds a NUL (\\u0000)", false);
    if (!open_.back().keys.insert(name).second) {
      return fail(fmt::format("key {} appears twice in one object", quoted_excerpt(name)), false);
    }
    open_.back().pending_key = name;
    return true;
  }
  bool parse_error(std::size_t, const std::string& token,
                   const nlohmann::detail::exception& e) override {
    // "[json.exception.parse_error.101] parse error at ...; last read: '<token>'": the text after
    // the id, with the token it echoes quoted short and escaped.
    std::string text = e.what();
    if (const std::size_t id_end = text.find("] "); id_end != std::string::npos) {
      text.erase(0, id_end + 2);
    }
    if (const std::size_t last = text.find("; last read: "); last != std::string::npos) {
      text = fmt::format("{}; last read: {}", text.substr(0, last), quoted_excerpt(token));
    }
    return fail(std::move(text), true);
  }

 private:
  int max_depth_;
  std::vector<OpenContainer> open_;

  // The place of the innermost open container, and with `pending` of the value it waits for.
  void locate(bool pending) {
    pointer.clear();
    dotted.clear();
    auto append = [&](const std::string& segment, bool index) {
      const std::string shown = escaped_excerpt(segment);
      pointer.append("/").append(shown);
      if (index) {
        dotted.append("[").append(shown).append("]");
      } else {
        if (!dotted.empty()) dotted.push_back('.');
        dotted.append(shown);
      }
    };
    for (std::size_t i = 1; i < open_.size(); ++i) {
      if (pointer.size() > kMaxQuotedPathChars) {  // a deep place keeps its first levels
        pointer += "/...";
        dotted += "...";
        return;
      }
      append(open_[i].segment, open_[i].in_array);
    }
    if (pending && !open_.empty()) {
      const OpenContainer& top = open_.back();
      if (top.value->is_array()) {
        append(std::to_string(top.value->size()), true);
      } else if (!top.pending_key.empty()) {
        append(top.pending_key, false);
      }
    }
  }
  bool fail(std::string reason, bool pending) {
    if (error.empty()) {
      error = std::move(reason);
      locate(pending);
    }
    return false;
  }
  // Puts `value` in the innermost open container; the whole document when there is none.
  nlohmann::json* add(nlohmann::json value) {
    if (open_.empty()) {
      document = std::move(value);
      return &document;
    }
    nlohmann::json& container = *open_.back().value;
    if (container.is_array()) {
      container.push_back(std::move(value));
      return &container.back();
    }
    nlohmann::json& slot = container[open_.back().pending_key];
    slot = std::move(value);
    return &slot;
  }
  bool open(nlohmann::json container) {
    if (static_cast<int>(open_.size()) >= max_depth_) {
      return fail(fmt::format("nested deeper than {} levels", max_depth_), true);
    }
    OpenContainer entry{nullptr, "", false};
    if (!open_.empty()) {
      const OpenContainer& parent = open_.back();
      entry.in_array = parent.value->is_array();
      entry.segment = entry.in_array ? std::to_string(parent.value->size()) : parent.pending_key;
    }
    entry.value = add(std::move(container));
    open_.push_back(std::move(entry));
    return true;
  }
  bool close() {
    open_.pop_back();
    return true;
  }
};

}  // namespace

nlohmann::json parse_json(std::string_view text, std::string_view what, int max_depth) {
  // The parser would take a NUL byte for the end of the text and ignore what follows it.
  if (const std::size_t nul = text.find('\0'); nul != std::string_view::npos) {
    throw JsonError(what, fmt::format("a NUL byte at offset {}", nul), "", "");
  }
  // The parser keeps its own stack, but the walks over a document recurse: the depth is refused
  // before a document exists.
  StrictJsonBuilder builder(max_depth);
  const bool parsed = nlohmann::json::sax_parse(text.begin(), text.end(), &builder);
  if (!parsed || !builder.error.empty()) {
    throw JsonError(what, builder.error.empty() ? "not JSON" : builder.error, builder.pointer,
                    builder.dotted);
  }
  return std::move(builder.document);
}

nlohmann::json parse_json(std::string_view text, std::string_view what) {
  return parse_json(text, what, kMaxJsonDepth);
}

nlohmann::json read_json(const fs::path& path) {
  return parse_json(read_regular_file(path, kMaxJsonFileBytes, "JSON file"),
                    quoted_excerpt(path.string(), kMaxQuotedPathChars));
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
