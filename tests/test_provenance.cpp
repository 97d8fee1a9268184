// The provenance block every metrics.json carries (docs/report.md): what it says of this build,
// and that every program writing a metrics.json writes it, with its own command line.
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/results/provenance.hpp"
#include "temporary_folder.hpp"

namespace {

using nlohmann::json;

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The first line a shell command prints, or "" when it fails.
std::string first_line_of(const std::string& command) {
  FILE* pipe = ::popen((command + " 2>/dev/null").c_str(), "r");
  if (pipe == nullptr) return "";
  char line[256] = {};
  const bool read = std::fgets(line, sizeof line, pipe) != nullptr;
  const int status = ::pclose(pipe);
  if (!read || status != 0) return "";
  std::string text = line;
  while (!text.empty() && (text.back() == '\n' || text.back() == '\r')) text.pop_back();
  return text;
}

bool is_digit(char c) {
  return std::isdigit(static_cast<unsigned char>(c)) != 0;
}

// "N.N.N", each N one or more digits, and after it anything when `more` allows it. (Not
// std::regex: GCC 12 reports a false -Wmaybe-uninitialized in <regex> at -O1.)
bool is_version(std::string_view text, bool more) {
  std::size_t i = 0;
  for (int part = 0; part < 3; ++part) {
    if (part > 0 && (i == text.size() || text[i++] != '.')) return false;
    const std::size_t start = i;
    while (i < text.size() && is_digit(text[i])) ++i;
    if (i == start) return false;
  }
  return more || i == text.size();
}

// Whether `text` has the shape `shape`, in which '#' stands for one digit.
bool has_shape(std::string_view text, std::string_view shape) {
  if (text.size() != shape.size()) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (shape[i] == '#' ? !is_digit(text[i]) : text[i] != shape[i]) return false;
  }
  return true;
}

}  // namespace

TEST_CASE("provenance: the shape checks tell versions and dates from other text", "[provenance]") {
  CHECK(is_version("1.10.0", false));
  CHECK_FALSE(is_version("1.10.0-rc1", false));
  CHECK(is_version("3.4.0-rc1", true));
  CHECK_FALSE(is_version("1.10", true));
  CHECK_FALSE(is_version("1..0", true));
  CHECK_FALSE(is_version("v1.2.3", true));
  CHECK(has_shape("2026-12-17T09:30:00Z", "####-##-##T##:##:##Z"));
  CHECK_FALSE(has_shape("2026-12-17 09:30:00Z", "####-##-##T##:##:##Z"));
  CHECK_FALSE(has_shape("2026-12-1T09:30:00Z", "####-##-##T##:##:##Z"));
}

TEST_CASE("provenance: the block names this build, its libraries, the machine and the run",
          "[provenance]") {
  const json block = ctol::provenance();
  CHECK(block["suite"]["name"] == "ctol");
  CHECK(is_version(block["suite"]["version"].get<std::string>(), false));
  const std::string commit = block["suite"]["commit"].get<std::string>();
  const std::string head =
      first_line_of(fmt::format("git -C '{}' rev-parse HEAD", CTOL_SOURCE_DIR));
  if (head.empty()) {
    CHECK(commit == "unknown");
    CHECK(block["suite"]["dirty"].is_null());
  } else {
    // The build step refreshes the commit: the tests are built from the tree they run in.
    CHECK(commit == head);
    CHECK(block["suite"]["dirty"].is_boolean());
  }
  CHECK(!block["build"]["compiler"].get<std::string>().empty());
  CHECK(block["build"]["flags"].get<std::string>().find("-std=c++20") != std::string::npos);
  CHECK(block["libraries"]["fmt"] ==
        fmt::format("{}.{}.{}", FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100));
  CHECK(block["libraries"]["nlohmann_json"] == fmt::format("{}.{}.{}", NLOHMANN_JSON_VERSION_MAJOR,
                                                           NLOHMANN_JSON_VERSION_MINOR,
                                                           NLOHMANN_JSON_VERSION_PATCH));
  for (const char* library : {"sundials", "eigen", "cli11"}) {
    INFO(library);
    CHECK(is_version(block["libraries"][library].get<std::string>(), true));
  }
  CHECK(block["machine"]["cores"].get<unsigned>() >= 1);
  CHECK(!block["machine"]["cpu"].get<std::string>().empty());
  // The date is now, in UTC, ISO 8601.
  const std::string date = block["date_utc"].get<std::string>();
  REQUIRE(has_shape(date, "####-##-##T##:##:##Z"));
  std::tm utc{};
  strptime(date.c_str(), "%Y-%m-%dT%H:%M:%SZ", &utc);
  CHECK(std::abs(std::difftime(timegm(&utc), std::time(nullptr))) < 120.0);
  // The command line is this process's: the test runner first.
  const json arguments = block["command_line"];
  REQUIRE(arguments.is_array());
  REQUIRE(!arguments.empty());
  CHECK(arguments[0].get<std::string>().find("ctol_tests") != std::string::npos);
}

TEST_CASE("provenance: with_provenance adds the block, without_provenance takes it away",
          "[provenance]") {
  const json document = {{"x", 1.5}, {"settings", {{"a", 1}}}};
  const json stamped = ctol::with_provenance(document);
  CHECK(stamped.contains(ctol::kProvenanceKey));
  CHECK(stamped["x"] == 1.5);
  CHECK(ctol::without_provenance(stamped) == document);
  CHECK(ctol::without_provenance(document) == document);
  CHECK(ctol::without_provenance(json::array({1, 2})) == json::array({1, 2}));
}

TEST_CASE("provenance: every program's metrics.json carries the block with its command line",
          "[provenance]") {
  const TemporaryFolder scratch;
  for (const std::string program :
       {"model", "gains", "fig2", "fig5", "fig6", "slips", "compare", "envelope", "robustness"}) {
    INFO(program);
    const std::string path = fmt::format("{}/{}", CTOL_BINARY_DIR, program);
    const std::string out = (scratch / program).string();
    const std::string command =
        fmt::format("'{}' --smoke --out '{}' > '{}.log' 2>&1", path, out, out);
    REQUIRE(std::system(command.c_str()) == 0);
    const json metrics = json::parse(read_text(scratch / program / "metrics.json"));
    REQUIRE(metrics.contains(ctol::kProvenanceKey));
    const json& block = metrics[ctol::kProvenanceKey];
    CHECK(block["command_line"] == json::array({path, "--smoke", "--out", out}));
    CHECK(block["suite"]["commit"] == ctol::provenance()["suite"]["commit"]);
    for (const char* key : {"suite", "build", "libraries", "machine", "date_utc"}) {
      CHECK(block.contains(key));
    }
  }
}
