// Results on disk: single files atomically, result folders as a whole, and the health checks
// that keep a meaningless number out of them.
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/input_text.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/results/strict_json.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
namespace fs = std::filesystem;

namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> names_in(const fs::path& folder) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(folder)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

void write_set(const fs::path& target, const std::string& tag, bool second_file = true) {
  ResultFolder folder(target, "test");
  write_file_atomically(folder.file("a.csv"), tag);
  if (second_file) write_file_atomically(folder.file("b.csv"), tag);
  folder.commit();
}

}  // namespace

TEST_CASE("results io: atomic writes leave no temporary and refuse NaN", "[results_io]") {
  const TemporaryFolder scratch;
  write_json(scratch / "a" / "metrics.json", {{"x", 1.5}});
  CHECK(read_json(scratch / "a" / "metrics.json")["x"] == 1.5);
  CHECK_THROWS_AS(write_json(scratch / "b.json", {{"x", {1.0, NAN}}}), Error);
  CHECK(!fs::exists(scratch / "b.json"));
  CHECK(names_in(scratch.path()) == std::vector<std::string>{"a"});
  CHECK(names_in(scratch / "a") == std::vector<std::string>{"metrics.json"});  // no .tmp
}

TEST_CASE("results io: CSV has a header and round-trips doubles exactly", "[results_io]") {
  CsvTable table({"t_s", "value"});
  table.add_row({0.1, 1.0 / 3.0});
  CHECK_THROWS_AS(table.add_row({1.0}), Error);
  const std::string text = table.to_string();
  CHECK(text.rfind("t_s,value\n", 0) == 0);
  const double back = std::stod(text.substr(text.find(',', 10) + 1));
  CHECK(back == 1.0 / 3.0);
  // The streamed file is the same text, also past the 1 MiB chunk.
  for (int i = 0; i < 60000; ++i) table.add_row({i * 0.01, std::sqrt(i)});
  const TemporaryFolder scratch;
  table.write(scratch / "t.csv");
  CHECK(read_text(scratch / "t.csv") == table.to_string());
}

TEST_CASE("results io: a result folder is committed whole and replaces the old one whole",
          "[results_io]") {
  const TemporaryFolder scratch;
  const fs::path target = scratch / "fig";
  write_set(target, "old");
  CHECK(names_in(target) == std::vector<std::string>{".ctol-results", "a.csv", "b.csv"});
  write_set(target, "new", false);
  // b.csv of the old run is gone: the folder was replaced, not written into.
  CHECK(names_in(target) == std::vector<std::string>{".ctol-results", "a.csv"});
  CHECK(read_text(target / "a.csv") == "new");
  CHECK(staging_folders_beside(target) == 0);
  CHECK(fs::exists(scratch / ".fig.lock"));  // the lock file stays: removing it would race
}

TEST_CASE("results io: a run that fails before commit leaves the old set as it was",
          "[results_io]") {
  const TemporaryFolder scratch;
  const fs::path target = scratch / "fig";
  write_set(target, "old");
  SECTION("an exception between two files") {
    try {
      ResultFolder folder(target);
      write_file_atomically(folder.file("a.csv"), "new");
      throw Error("the computation failed");
    } catch (const Error&) {
    }
  }
  SECTION("a file that cannot be written (a folder stands in its place)") {
    ResultFolder folder(target);
    write_file_atomically(folder.file("a.csv"), "new");
    fs::create_directory(folder.file("b.csv"));
    // Refused before anything is written: a rename would replace the folder.
    CHECK_THROWS_WITH(write_file_atomically(folder.file("b.csv"), "new"),
                      Contains("is not a regular file"));
  }
  SECTION("the staging folder vanished before commit") {
    ResultFolder folder(target);
    write_file_atomically(folder.file("a.csv"), "new");
    fs::remove_all(folder.staging());
    std::ofstream(folder.staging()) << "a file in place of the staging folder";
    CHECK_THROWS_AS(folder.commit(), Error);
    fs::remove(folder.staging());
  }
  CHECK(names_in(target) == std::vector<std::string>{".ctol-results", "a.csv", "b.csv"});
  CHECK(read_text(target / "a.csv") == "old");
  CHECK(read_text(target / "b.csv") == "old");
  CHECK(staging_folders_beside(target) == 0);
}

TEST_CASE("results io: leftovers of dead runs go, those of live runs stay", "[results_io]") {
  const TemporaryFolder scratch;
  const fs::path target = scratch / "fig";
  // A pid that is certainly dead: a child that has exited and been reaped.
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  ::waitpid(child, nullptr, 0);
  const fs::path dead = scratch / (".fig.staging-" + std::to_string(child) + "-0000abcd");
  const fs::path live = scratch / ".fig.staging-1-0000abcd";  // pid 1 is always alive
  fs::create_directories(dead / "sub");
  std::ofstream(dead / "a.csv.tmp1") << "partial";
  fs::create_directories(live);
  {
    const ResultFolder folder(target);
    CHECK(!fs::exists(dead));
    CHECK(fs::exists(live));
  }
  CHECK(staging_folders_beside(target) == 1);  // the live one only: not committed, ours is gone
}

TEST_CASE("results io: a target that is not a result folder is refused", "[results_io]") {
  const TemporaryFolder scratch;
  CHECK_THROWS_WITH(ResultFolder(""), Contains("must not be empty"));
  std::ofstream(scratch / "file") << "x";
  CHECK_THROWS_WITH(ResultFolder(scratch / "file"), Contains("is not a folder"));
  fs::create_directories(scratch / "home" / ".config");
  CHECK_THROWS_WITH(ResultFolder(scratch / "home"), Contains("'.config', which no run"));
  // An empty folder, and a folder of an earlier version (CSV and JSON files only), may go.
  fs::create_directories(scratch / "empty");
  CHECK_NOTHROW(ResultFolder(scratch / "empty"));
  fs::create_directories(scratch / "old");
  std::ofstream(scratch / "old" / "metrics.json") << "{}";
  std::ofstream(scratch / "old" / "trajectory.csv.tmp1234") << "t_s";
  write_set(scratch / "old", "new");
  CHECK(names_in(scratch / "old") == std::vector<std::string>{".ctol-results", "a.csv", "b.csv"});
}

TEST_CASE("results io: SIGTERM removes the staging folder and still kills", "[results_io]") {
  const TemporaryFolder scratch;
  const fs::path target = scratch / "fig";
  write_set(target, "old");
  const pid_t child = ::fork();
  if (child == 0) {
    remove_staging_on_termination_signals();
    ResultFolder folder(target);
    write_file_atomically(folder.file("a.csv"), "new");
    fs::create_directories(folder.file("sub") / "deeper");
    std::ofstream(folder.file("sub") / "deeper" / "x") << "x";
    ::raise(SIGTERM);
    ::_exit(0);  // not reached
  }
  int status = 0;
  ::waitpid(child, &status, 0);
  CHECK(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGTERM);
  CHECK(staging_folders_beside(target) == 0);
  CHECK(read_text(target / "a.csv") == "old");
}

TEST_CASE("results io: health checks name the number that has lost its meaning", "[results_io]") {
  nlohmann::json document = {{"residual_41", 5.7e-8}, {"history", {1.0, 2.0}}};
  CHECK_NOTHROW(check_numbers_sane(document, "metrics.json"));
  // What fig5 once wrote with CL_delta_e = 1e-300.
  document["residual_41"] = 9e299;
  CHECK_THROWS_WITH(check_numbers_sane(document, "metrics.json"),
                    Contains("health check failed: metrics.json /residual_41 = 9e+299") &&
                        Contains("not below 1e+12"));
  document["residual_41"] = 1.0;
  document["history"][1] = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(check_numbers_sane(document, "metrics.json"),
                    Contains("/history/1 = nan is not finite"));
  CsvTable table({"t_s", "theta_rad"});
  table.add_row({0.0, 0.02});
  CHECK_NOTHROW(check_numbers_sane(table, "theta_star.csv"));
  table.add_row({0.01, -1e13});
  CHECK_THROWS_WITH(check_numbers_sane(table, "theta_star.csv"),
                    Contains("theta_star.csv row 2 column theta_rad"));
  CHECK_NOTHROW(check_at_most(1e-8, 1e-3, "residual of (41)", "rad/s^2", "why"));
  CHECK_THROWS_WITH(check_at_most(2e-3, 1e-3, "residual of (41)", "rad/s^2", "why"),
                    Contains("health check failed: residual of (41) = 0.002 rad/s^2, above its "
                             "bound 0.001 rad/s^2 (why)"));
  CHECK_THROWS_AS(check_at_most(std::nan(""), 1.0, "x", "", ""), Error);
}

namespace {

// The JsonError a text gets, or none.
std::optional<JsonError> json_error(const std::string& text) {
  try {
    parse_json(text, "'board.json'");
  } catch (const JsonError& e) {
    return e;
  }
  return std::nullopt;
}

}  // namespace

TEST_CASE("results io: one strict JSON parse refuses a key twice at any depth, with its place",
          "[results_io]") {
  const auto top = json_error(R"({"a": 1, "a": 2})");
  REQUIRE(top);
  CHECK(top->what() ==
        std::string("'board.json' is not valid JSON: key 'a' appears twice in one object (at the "
                    "top level)"));
  const auto nested = json_error(R"({"rows": [{"cells": {"x": 1, "y": 2, "x": 3}}]})");
  REQUIRE(nested);
  CHECK(nested->pointer() == "/rows/0/cells");
  CHECK(nested->dotted_path() == "rows[0].cells");
  CHECK_THAT(nested->what(), Contains("key 'x' appears twice in one object (at /rows/0/cells)"));
  // The same key in two objects is no fault; read_json (every file reader) refuses a twice key.
  CHECK_NOTHROW(parse_json(R"({"a": {"x": 1}, "b": {"x": 1}, "x": [{"x": 1}, {"x": 2}]})", "t"));
  const TemporaryFolder scratch;
  std::ofstream(scratch / "board.json") << R"({"cells": [{"verdict": "pass", "verdict": "fail"}]})";
  CHECK_THROWS_WITH(read_json(scratch / "board.json"),
                    Contains("board.json' is not valid JSON: key 'verdict' appears twice") &&
                        Contains("(at /cells/0)"));
}

TEST_CASE("results io: the JSON parse names a number overflow, a NUL and the depth at their place",
          "[results_io]") {
  const auto overflow = json_error(R"({"duration_s": [1, 1e400]})");
  REQUIRE(overflow);
  CHECK(overflow->what() == std::string("'board.json' is not valid JSON: number overflow parsing "
                                        "'1e400' (at /duration_s/1)"));
  CHECK(overflow->dotted_path() == "duration_s[1]");
  const auto huge_integer =
      json_error(R"({"n": -99999999999999999999999)" + std::string(400, '9') + "}");
  REQUIRE(huge_integer);
  CHECK(huge_integer->pointer() == "/n");
  const auto after_nul = json_error(std::string("{\"a\": 1}\0{\"b\": 2}", 17));
  REQUIRE(after_nul);
  CHECK_THAT(after_nul->what(), Contains("a NUL byte at offset 8"));
  const auto escaped_nul = json_error(R"({"name": "dc8\u0000.json"})");
  REQUIRE(escaped_nul);
  CHECK_THAT(escaped_nul->what(), Contains("a string holds a NUL") && Contains("(at /name)"));
  const auto trailing = json_error(R"({"a": 1} {"b": 2})");
  REQUIRE(trailing);
  CHECK_THAT(trailing->what(), Contains("expected end of input"));
  CHECK_THAT(trailing->what(), !Contains("json.exception"));
  const auto deep = json_error("{\"a\": " + std::string(kMaxJsonDepth, '[') +
                               std::string(kMaxJsonDepth, ']') + "}");
  REQUIRE(deep);
  CHECK(deep->reason() == fmt::format("nested deeper than {} levels", kMaxJsonDepth));
  CHECK(std::string(deep->what()).size() < 400);  // a deep place keeps its first levels
  // A hostile key is quoted short and escaped: given twice, or with a control character the
  // parser refuses (its own message would quote the whole token).
  const auto long_twice = json_error("{\"" + std::string(100000, 'k') + "\": 1, \"" +
                                     std::string(100000, 'k') + "\": 2}");
  REQUIRE(long_twice);
  CHECK_THAT(long_twice->what(), Contains("(100000 bytes) appears twice"));
  CHECK(std::string(long_twice->what()).size() < 200);
  const auto long_key = json_error("{\"" + std::string(100000, 'k') + "\x01\": 1, \"" +
                                   std::string(100000, 'k') + "\x01\": 2}");
  REQUIRE(long_key);
  CHECK(std::string(long_key->what()).size() < 400);
}

TEST_CASE("results io: an input echoed in a message is short, escaped and one line",
          "[results_io]") {
  CHECK(quoted_excerpt("x_m,ground_m") == "'x_m,ground_m'");
  CHECK(quoted_excerpt(std::string("a\0b\n\xff'\\", 7)) == "'a\\x00b\\x0a\\xff\\'\\\\'");
  const std::string long_text = std::string(50, 'a') + std::string(100000, 'b') + "END";
  const std::string quoted = quoted_excerpt(long_text);
  CHECK(quoted.size() < 80);
  CHECK_THAT(quoted, StartsWith("'aaaa") && Contains("...") && Contains("END' (100053 bytes)"));
  CHECK(escaped_excerpt(std::string(200, '\x1b')).size() <= kMaxQuotedChars);
  CHECK(strict_decimal(" -12.5e1\t") == -125.0);
  CHECK(strict_decimal("+3") == 3.0);
  CHECK(strict_decimal(".5") == 0.5);
  for (const char* bad : {"0x10", "inf", "nan", "", "1e400", "1,5", "1.5m", "e5", "--1", "1e"}) {
    CHECK(!strict_decimal(bad));
  }
}
