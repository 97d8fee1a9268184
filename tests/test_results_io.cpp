// Results on disk: single files atomically, result folders as a whole, and the health checks
// that keep a meaningless number out of them.
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using Catch::Matchers::Contains;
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
