// The scoreboard's checks of what it is given: --verify checks the whole results file against
// schema version 1 before it re-runs anything (every violation one line naming the row and the
// field), reads its scenarios only from the scenario folder, and the command line refuses
// empty or repeated list items, options --verify does not use, and scenario folders whose
// *.json entries are no scenario files.
#include <algorithm>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scoreboard/scoreboard.hpp"
#include "program_runs.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using Catch::Matchers::Contains;
using nlohmann::json;

namespace {

// The paper's Fig 6 scenario cut to 2 s (its settled-error limit from 1 s) as `file`.
void write_two_second_scenario(const std::filesystem::path& file) {
  json document = read_json(std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios" / "fig6.json");
  document["duration_s"] = 2.0;
  document["spec"]["settled_error"]["after_s"] = 1.0;
  std::ofstream(file) << document.dump(2);
}

// A board of two scenarios x two methods (4 rows) of a folder `scenarios` in `folder`.
json two_by_two_board(const TemporaryFolder& folder) {
  std::filesystem::create_directory(folder / "scenarios");
  write_two_second_scenario(folder / "scenarios" / "short_a.json");
  write_two_second_scenario(folder / "scenarios" / "short_b.json");
  ScoreboardOptions options;
  options.scenario_folder = folder / "scenarios";
  options.methods = {"naive_inversion", "feedback_only"};
  options.threads = 1;
  return to_json(run_scoreboard(options));
}

struct Tampering {
  const char* what;
  std::function<void(json&)> edit;
  const char* expected;  // in the error's text
};

const std::vector<Tampering>& tamperings() {
  static const std::vector<Tampering> list = {
      {"a deleted row", [](json& d) { d["rows"].erase(3); }, "rows: 3 rows"},
      {"no row", [](json& d) { d["rows"] = json::array(); }, "rows: 0 rows"},
      {"a duplicated row", [](json& d) { d["rows"][2] = d["rows"][1]; }, "rows[2].scenario"},
      {"rows out of order", [](json& d) { std::swap(d["rows"][0], d["rows"][1]); },
       "rows[0].method"},
      {"scenarios not the rows'", [](json& d) { d["scenarios"][1] = "short_c"; },
       "rows[2].scenario"},
      {"scenarios out of order", [](json& d) { std::swap(d["scenarios"][0], d["scenarios"][1]); },
       "scenarios[1]"},
      {"methods out of order", [](json& d) { std::swap(d["methods"][0], d["methods"][1]); },
       "methods[1]"},
      {"an inversion time too few", [](json& d) { d["inversion_cpu_time_s"].erase(1); },
       "inversion_cpu_time_s: 1 entries"},
      {"a null inversion time", [](json& d) { d["inversion_cpu_time_s"][0] = nullptr; },
       "inversion_cpu_time_s[0]"},
      {"a field more in a row", [](json& d) { d["rows"][1]["extra"] = 1; },
       "rows[1].extra: not a field of schema version 1"},
      {"a field more at the top", [](json& d) { d["extra"] = 1; },
       "extra: not a field of schema version 1"},
      {"a field less in a row", [](json& d) { d["rows"][1].erase("steps"); },
       "rows[1].steps: missing"},
      {"a margin's unit changed", [](json& d) { d["rows"][1]["margins"][0]["unit"] = "ft"; },
       "rows[1].margins[0].unit"},
      {"a margin duplicated",
       [](json& d) { d["rows"][1]["margins"][1] = d["rows"][1]["margins"][0]; },
       "rows[1].margins[1].limit"},
      {"margins reordered",
       [](json& d) { std::swap(d["rows"][1]["margins"][0], d["rows"][1]["margins"][1]); },
       "rows[1].margins[0].limit"},
      {"a margin more",
       [](json& d) { d["rows"][1]["margins"].push_back(d["rows"][1]["margins"][0]); },
       "rows[1].margins"},
      {"a null CPU time", [](json& d) { d["rows"][0]["cpu_time_s"] = nullptr; },
       "rows[0].cpu_time_s"},
      {"a negative CPU time", [](json& d) { d["rows"][0]["cpu_time_s"] = -1.0; },
       "rows[0].cpu_time_s"},
      {"a negative step count", [](json& d) { d["rows"][1]["steps"] = -5; }, "rows[1].steps"},
      {"schema_version as text", [](json& d) { d["schema_version"] = "1"; },
       "schema_version: an integer expected, not a string"},
      {"schema_version 2", [](json& d) { d["schema_version"] = 2; }, "schema_version: 2"},
      {"a scenario outside the folder",
       [](json& d) {
         d["scenarios"][0] = "../outside";
         d["rows"][0]["scenario"] = d["rows"][1]["scenario"] = "../outside";
       },
       "scenarios[0]: '../outside' is not a scenario name"},
      {"an absolute scenario path",
       [](json& d) {
         d["scenarios"][0] = "/etc/passwd";
         d["rows"][0]["scenario"] = d["rows"][1]["scenario"] = "/etc/passwd";
       },
       "scenarios[0]: '/etc/passwd' is not a scenario name"},
      {"a scenario the folder does not have",
       [](json& d) {
         d["scenarios"][0] = "short_0";
         d["rows"][0]["scenario"] = d["rows"][1]["scenario"] = "short_0";
       },
       "scenarios[0]: no scenario file 'short_0.json' in"},
  };
  return list;
}

std::string program(const char* name) {
  return fmt::format("{}/{}", CTOL_BINARY_DIR, name);
}

}  // namespace

TEST_CASE("scoreboard --verify checks the whole file against its schema before any re-run",
          "[scoreboard]") {
  const TemporaryFolder folder;
  const json board = two_by_two_board(folder);
  REQUIRE(board["rows"].size() == 4);
  CHECK(verify_scoreboard(board, {}, 1e-9, 1).empty());
  CHECK(verify_scoreboard(with_provenance(board), {}, 1e-9, 1).empty());
  // A copy of a scenario beside the folder, which "../outside" would name.
  write_two_second_scenario(folder / "outside.json");
  for (const Tampering& t : tamperings()) {
    INFO(t.what);
    json tampered = board;
    t.edit(tampered);
    CHECK_THROWS_WITH(verify_scoreboard(tampered, {}, 1e-9, 1), Contains(t.expected));
  }
}

TEST_CASE("scoreboard --verify prints every violation as a line of its own and exits 1",
          "[scoreboard]") {
  const TemporaryFolder folder;
  json board = two_by_two_board(folder);
  board["rows"][0]["cpu_time_s"] = nullptr;
  board["rows"][3]["worst_unit"] = 3;
  board["rows"][1]["extra"] = true;
  std::ofstream(folder / "tampered.json") << board.dump(2);
  const test_support::ProgramRun r = test_support::run_shell(
      folder.path(),
      fmt::format("{} --verify {}", program("scoreboard"), (folder / "tampered.json").string()));
  CHECK(r.exit_code == 1);
  CHECK_THROWS_AS(verify_scoreboard(board), ScoreboardSchemaError);
  CHECK_THAT(r.stderr_text, Contains("rows[0].cpu_time_s: a number >= 0 expected, not null"));
  CHECK_THAT(r.stderr_text, Contains("rows[1].extra: not a field of schema version 1"));
  CHECK_THAT(r.stderr_text, Contains("rows[3].worst_unit: a string expected, not a number"));
  CHECK(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n') == 3);
  CHECK(r.stdout_text.find("differs") == std::string::npos);  // nothing was re-run
}

// The JSON reader of every file of the suite (read_json) refuses a duplicated key.
TEST_CASE("scoreboard --verify refuses a results file with a duplicated key", "[scoreboard]") {
  const TemporaryFolder folder;
  const json board = two_by_two_board(folder);
  std::string text = board.dump(2);
  text.insert(text.find('{') + 1, "\"schema\": \"something else\",");
  std::ofstream(folder / "duplicated.json") << text;
  const test_support::ProgramRun r = test_support::run_shell(
      folder.path(),
      fmt::format("{} --verify {}", program("scoreboard"), (folder / "duplicated.json").string()));
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.stderr_text, Contains("key 'schema' appears twice"));
}

namespace {

// The scoreboard's command line on `folder` holding one 2 s scenario, short_a, into folder/board.
std::string one_scenario_board(const TemporaryFolder& folder) {
  write_two_second_scenario(folder / "short_a.json");
  return fmt::format("{} --scenario-folder {} --threads 1 --out {}", program("scoreboard"),
                     folder.path().string(), (folder / "board").string());
}

}  // namespace

TEST_CASE("scoreboard and compare refuse an empty or repeated item of a name list (exit 2)",
          "[scoreboard]") {
  const TemporaryFolder folder;
  const std::string board = one_scenario_board(folder);
  for (const char* option :
       {"--methods feedback_only,", "--methods ,feedback_only", "--methods ,",
        "--methods feedback_only,,naive_inversion", "--methods feedback_only,feedback_only",
        "--methods ''", "--scenarios short_a,", "--scenarios short_a,,short_a"}) {
    INFO(option);
    const test_support::ProgramRun r =
        test_support::run_shell(folder.path(), fmt::format("{} {}", board, option));
    CHECK(r.exit_code == 2);
    CHECK(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n') == 1);
  }
  const test_support::ProgramRun trailing =
      test_support::run_shell(folder.path(), board + " --methods feedback_only,");
  CHECK_THAT(trailing.stderr_text,
             Contains("--methods 'feedback_only,': an empty name after the last comma"));
  for (const char* option : {"--methods feedback_only,", "--methods ,feedback_only",
                             "--methods feedback_only,,naive_inversion"}) {
    INFO(option);
    const test_support::ProgramRun r = test_support::run_shell(
        folder.path(), fmt::format("{} --smoke --out {} {}", program("compare"),
                                   (folder / "compare").string(), option));
    CHECK(r.exit_code == 2);
    CHECK_THAT(r.stderr_text, Contains("an empty name"));
  }
  CHECK(!std::filesystem::exists(folder / "board"));
  CHECK(!std::filesystem::exists(folder / "compare"));
}

TEST_CASE("scoreboard --skip-methods runs every registered controller but those named",
          "[scoreboard]") {
  const TemporaryFolder folder;
  const std::string board = one_scenario_board(folder);
#ifdef CTOL_HAVE_IPOPT
  const std::vector<std::string> skipped = {"nonlinear_mpc", "feedback_only"};  // MPC for time
#else
  const std::vector<std::string> skipped = {"feedback_only"};  // no nonlinear_mpc in this build
#endif
  const test_support::ProgramRun run = test_support::run_shell(
      folder.path(), fmt::format("{} --skip-methods {}", board, fmt::join(skipped, ",")));
  REQUIRE(run.exit_code == 0);
  // The program's registry, from its --list-methods: a name per line that does not start blank.
  const test_support::ProgramRun listed =
      test_support::run_shell(folder.path(), program("scoreboard") + " --list-methods");
  REQUIRE(listed.exit_code == 0);
  std::vector<std::string> registered;
  std::istringstream lines(listed.stdout_text);
  for (std::string line; std::getline(lines, line);) {
    if (!line.empty() && line[0] != ' ') registered.push_back(line.substr(0, line.find(':')));
  }
  REQUIRE(registered.size() >= 3);
  std::vector<std::string> expected = registered;
  for (const std::string& name : skipped) std::erase(expected, name);
  const json results = read_json(folder / "board" / "results.json");
  CHECK(results.at("methods").get<std::vector<std::string>>() == expected);
  CHECK(results.at("rows").size() == expected.size());
  std::filesystem::remove_all(folder / "board");
  std::string all;  // every registered name, comma-separated
  for (const std::string& name : registered) all += (all.empty() ? "" : ",") + name;
  const std::vector<std::string> refused = {
      "--skip-methods feedback_only,no_such_method", "--skip-methods feedback_only,",
      "--skip-methods feedback_only --methods naive_inversion", "--skip-methods " + all};
  for (const std::string& option : refused) {
    INFO(option);
    const test_support::ProgramRun r =
        test_support::run_shell(folder.path(), fmt::format("{} {}", board, option));
    CHECK(r.exit_code == 2);
    CHECK(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n') == 1);
  }
  CHECK(!std::filesystem::exists(folder / "board"));
}

TEST_CASE("scoreboard --verify refuses the options it does not use (exit 2)", "[scoreboard]") {
  const TemporaryFolder folder;
  std::ofstream(folder / "results.json") << "{}";
  const std::string verify =
      fmt::format("{} --verify {}", program("scoreboard"), (folder / "results.json").string());
  for (const char* option : {"--methods feedback_only", "--skip-methods naive_inversion",
                             "--scenarios fig6", "--out somewhere", "--pin", "--list-methods"}) {
    INFO(option);
    const test_support::ProgramRun r =
        test_support::run_shell(folder.path(), fmt::format("{} {}", verify, option));
    CHECK(r.exit_code == 2);
    const std::string name = std::string(option).substr(0, std::string(option).find(' '));
    CHECK_THAT(r.stderr_text, Contains(name + ": not used by --verify"));
  }
  const test_support::ProgramRun tolerance = test_support::run_shell(
      folder.path(), fmt::format("{} --tolerance 1e-6 --out {}", program("scoreboard"),
                                 (folder / "board").string()));
  CHECK(tolerance.exit_code == 2);
  CHECK_THAT(tolerance.stderr_text, Contains("--tolerance: only used by --verify"));
}

TEST_CASE("scoreboard refuses a scenario folder whose *.json entries are no scenario files",
          "[scoreboard]") {
  const TemporaryFolder folder;
  const auto board = [&](const std::filesystem::path& scenarios) {
    return test_support::run_shell(
        folder.path(),
        fmt::format("{} --scenario-folder {} --methods feedback_only --threads 1 --out {}",
                    program("scoreboard"), scenarios.string(), (folder / "board").string()));
  };
  write_two_second_scenario(folder / "file.json");
  const test_support::ProgramRun file = board(folder / "file.json");
  CHECK(file.exit_code == 1);
  CHECK_THAT(file.stderr_text, Contains("is not a folder (a regular file)"));

  const std::filesystem::path scenarios = folder / "scenarios";
  std::filesystem::create_directory(scenarios);
  write_two_second_scenario(scenarios / "short_a.json");
  // A symbolic link loop that is not named *.json is no scenario: the board runs.
  std::filesystem::create_symlink("loop", scenarios / "loop");
  CHECK(board(scenarios).exit_code == 0);
  std::filesystem::remove(scenarios / "loop");

  const auto refused = [&](const std::string& expected) {
    const test_support::ProgramRun r = board(scenarios);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.stderr_text, Contains(expected));
    CHECK(std::count(r.stderr_text.begin(), r.stderr_text.end(), '\n') == 1);
  };
  std::filesystem::create_symlink("loop.json", scenarios / "loop.json");
  refused("'loop.json': Too many levels of symbolic links");
  std::filesystem::remove(scenarios / "loop.json");
  REQUIRE(::mkfifo((scenarios / "pipe.json").c_str(), 0600) == 0);
  refused("'pipe.json' is not a regular file (a FIFO)");
  std::filesystem::remove(scenarios / "pipe.json");
  std::filesystem::create_directory(scenarios / "sub.json");
  refused("'sub.json' is not a regular file (a folder)");
  std::filesystem::remove(scenarios / "sub.json");
  // A name that would break the table's columns or a line of the CSV.
  write_two_second_scenario(scenarios / "a|b.json");
  refused("'a|b' is not a scenario name");
  std::filesystem::remove(scenarios / "a|b.json");
  write_two_second_scenario(scenarios / "tab\there.json");
  refused("is not a scenario name");
}

TEST_CASE("a long or unprintable scenario name is quoted short and escaped", "[scoreboard]") {
  CHECK(scenario_name_problem("fig6").empty());
  const std::string problem = scenario_name_problem(std::string(100000, 'a') + "|\x01");
  CHECK_THAT(problem, Contains("(100002 bytes) is not a scenario name"));
  CHECK_THAT(problem, Contains("\\x01"));
  CHECK(problem.size() < 300);
}
