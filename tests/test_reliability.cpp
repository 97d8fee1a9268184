// What the sweeps, merge and the file writers and readers do with hostile sizes, paths and
// faults: counts that would wrap around, studies too large to hold, targets that are no regular
// file, FIFOs, NUL bytes, deep JSON, damaged restart files, errors on one MPI rank, a failed
// thread start, and signals around the commit.
#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/studies/envelope_study.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "ctol/sweep/sweep.hpp"
#include "program_runs.hpp"
#include "resource_limits.hpp"
#include "temporary_folder.hpp"

namespace {

using Catch::Matchers::Contains;
using nlohmann::json;

struct ShellRun {
  int exit_code;
  std::string out, err;
  double cpu_seconds;  // of everything the command line ran: not stretched by a loaded machine
};

using test_support::read_text;

std::string contents(const std::filesystem::path& path) {
  return read_text(path);
}

// Runs a shell command line; -1 as the exit code when it died of a signal.
ShellRun run(const TemporaryFolder& folder, const std::string& command_line) {
  test_support::ProgramRun r = test_support::run_shell(folder.path(), command_line);
  return {r.exit_code, std::move(r.stdout_text), std::move(r.stderr_text), r.cpu_seconds};
}

std::string program(const char* name) {
  return fmt::format("{}/{}", CTOL_BINARY_DIR, name);
}

long lines_of(const std::string& text) {
  return static_cast<long>(std::count(text.begin(), text.end(), '\n'));
}

void make_fifo(const std::filesystem::path& path) {
  REQUIRE(::mkfifo(path.c_str(), 0600) == 0);
}

bool names_a_fifo(const std::filesystem::path& path) {
  return std::filesystem::is_fifo(std::filesystem::symlink_status(path));
}

// A study whose cases cost nothing: row i is {"index": i, "square": i*i}.
class SquaresStudy final : public ctol::SweepStudy {
 public:
  explicit SquaresStudy(std::size_t cases) : cases_(cases) {}
  std::string name() const override { return "squares"; }
  json settings() const override { return {{"cases", cases_}}; }
  std::size_t case_count() const override { return cases_; }
  json compute_row(std::size_t index) const override {
    return {{"index", index}, {"square", index * index}};
  }
  std::string table_file() const override { return "squares.csv"; }
  std::string table(const std::vector<json>& rows) const override {
    std::string text = "index,square\n";
    for (const json& row : rows) {
      text += fmt::format("{},{}\n", row.at("index").get<std::size_t>(),
                          row.at("square").get<std::size_t>());
    }
    return text;
  }
  json summary(const std::vector<json>& rows) const override {
    std::size_t total = 0;
    for (const json& row : rows) total += row.at("square").get<std::size_t>();
    return {{"rows", rows.size()}, {"sum", total}};
  }

 private:
  std::size_t cases_;
};

std::string partial_header(const ctol::SweepStudy& study, const std::string& shard) {
  return json{{"ctol_sweep", 1},
              {"study", study.name()},
              {"fingerprint", ctol::fingerprint(study)},
              {"shard", shard},
              {"cases", study.case_count()}}
      .dump();
}

}  // namespace

// ---- the safe file writer -----------------------------------------------------------------------

TEST_CASE("reliability: the file writer refuses a device, FIFO, folder or symbolic link",
          "[reliability]") {
  const TemporaryFolder folder;
  const auto fifo = folder / "fifo";
  make_fifo(fifo);
  CHECK_THROWS_AS(ctol::write_file_atomically(fifo, "x"), ctol::InputError);
  CHECK(names_a_fifo(fifo));
  std::filesystem::create_directories(folder / "dir");
  CHECK_THROWS_AS(ctol::write_file_atomically(folder / "dir", "x"), ctol::InputError);
  CHECK(std::filesystem::is_directory(folder / "dir"));
  std::ofstream(folder / "theirs.txt") << "keep\n";
  std::filesystem::create_symlink(folder / "theirs.txt", folder / "link");
  CHECK_THROWS_AS(ctol::write_json(folder / "link", json{{"a", 1}}), ctol::InputError);
  CHECK(std::filesystem::is_symlink(folder / "link"));
  CHECK(contents(folder / "theirs.txt") == "keep\n");
  // A regular file is replaced, and no temporary stays beside it.
  ctol::write_file_atomically(folder / "theirs.txt", "new\n");
  CHECK(contents(folder / "theirs.txt") == "new\n");
  std::size_t entries = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder.path())) {
    (void)entry;
    ++entries;
  }
  CHECK(entries == 4);  // fifo, dir, theirs.txt, link

  // The program: --write-aircraft into a FIFO fails with one line and leaves it a FIFO.
  const ShellRun r = run(folder, fmt::format("timeout 60 {} --smoke --write-aircraft 1 {}",
                                             program("robustness"), fifo.string()));
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.err) == 1);
  CHECK_THAT(r.err, Contains("not a regular file"));
  CHECK(names_a_fifo(fifo));
}

// ---- counts and sizes -------------------------------------------------------------------------

TEST_CASE("reliability: every count is read by one checked parser, never wrapped around",
          "[reliability]") {
  using ctol::parse_count;
  CHECK(parse_count("0", 0, 10, "n") == 0);
  CHECK(parse_count("10", 0, 10, "n") == 10);
  CHECK(parse_count("18446744073709551615", 0, UINT64_MAX, "n") == UINT64_MAX);
  for (const char* bad : {"", "-1", "+1", " 1", "1 ", "1.5", "1e3", "0x10", "11",
                          "18446744073709551616", "99999999999999999999999999999"}) {
    INFO(bad);
    CHECK_THROWS_AS(parse_count(bad, 0, 10, "n"), ctol::InputError);
  }
  CHECK_THROWS_WITH(parse_count("0", 1, 10, "--samples"), Contains("--samples '0'"));
  CHECK_THROWS_AS(ctol::parse_grid("4294967296x4294967296"), ctol::InputError);
  CHECK_THROWS_AS(ctol::parse_grid("18446744073709551615x1"), ctol::InputError);
  CHECK_THROWS_AS(ctol::parse_grid("100000x100000"), ctol::InputError);
  CHECK_THROWS_AS(ctol::parse_shard("1/18446744073709551617"), ctol::InputError);
}

TEST_CASE("reliability: sizes that wrap, negative counts and seeds out of range are exit 2",
          "[reliability]") {
  const TemporaryFolder folder;
  const std::string out = (folder / "out").string();
  const std::vector<std::pair<const char*, const char*>> cases = {
      {"envelope", "--grid 4294967296x4294967296"},
      {"envelope", "--grid 18446744073709551615x1"},
      {"envelope", "--grid 100000x100000"},
      {"envelope", "--grid -1x2"},
      {"robustness", "--samples 6148914691236517206"},
      {"robustness", "--samples 1000000000000"},
      {"robustness", "--samples -1"},
      {"robustness", "--samples -2"},
      {"robustness", "--samples 18446744073709551616"},
      {"robustness", "--seed 18446744073709551616"},
      {"robustness", "--seed 1234567890123456789012345678901"},
      {"robustness", "--seed -1"},
      {"envelope", "--threads 100000"},
  };
  for (const auto& [name, bad] : cases) {
    const ShellRun r =
        run(folder, fmt::format("timeout 120 {} {} --out {}", program(name), bad, out));
    INFO(name << " " << bad << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(lines_of(r.err) == 1);
    // Refused at once, not after allocating or running: CPU time, which a loaded machine does
    // not stretch as it does the wall time.
    if (kCheckResourceLimits) CHECK(r.cpu_seconds < 2.0);
    CHECK(!std::filesystem::exists(out));
  }
  // Too many cases for one run: the message says how to run it in shards.
  const ShellRun big =
      run(folder, fmt::format("{} --grid 1000x200 --out {}", program("envelope"), out));
  CHECK(big.exit_code == 2);
  CHECK_THAT(big.err, Contains("shards"));
  CHECK_NOTHROW(ctol::check_sweep_size(200000, ctol::Shard{1, 2}));
  CHECK_THROWS_AS(ctol::check_sweep_size(200000, ctol::Shard{0, 1}), ctol::InputError);
  CHECK_THROWS_AS(ctol::check_sweep_size(ctol::kMaxStudyCases + 1, ctol::Shard{0, 100000}),
                  ctol::InputError);
}

TEST_CASE("reliability: a value outside its range is a bad command line (exit 2)",
          "[reliability]") {
  const TemporaryFolder folder;
  const std::string out = (folder / "out").string();
  const std::vector<std::pair<const char*, std::string>> cases = {
      {"robustness", "--samples 0"},
      {"robustness", "--sigmas 0"},
      {"robustness", "--sigmas nan"},
      {"robustness", "--sigmas 2"},
      {"robustness", "--sigmas -0.1"},
      {"robustness", "--only-case ''"},
      {"robustness", "--smoke --only-case 7"},
      {"robustness", "--smoke --only-case -1"},
      {"robustness", "--smoke --write-aircraft 1.5 x.json"},
      {"envelope", "--height-min 0"},
      {"envelope", "--height-max 1e300"},
      {"envelope", "--height-min 300 --height-max 200"},
      {"envelope", "--duration-min -1"},
      {"envelope", "--duration-max 1e9"},
      {"envelope", "--tail -1"},
      {"envelope", "--tail nan"},
  };
  for (const auto& [name, bad] : cases) {
    const ShellRun r = run(folder, fmt::format("{} {} --out {}", program(name), bad, out));
    INFO(name << " " << bad << ": " << r.err);
    CHECK(r.exit_code == 2);
    CHECK(lines_of(r.err) == 1);
    CHECK_THAT(r.err, Catch::StartsWith(std::string(name) + ": error: "));
    CHECK(!std::filesystem::exists(out));
  }
}

TEST_CASE("reliability: an argument with a line break still gives one line of error",
          "[reliability]") {
  const TemporaryFolder folder;
  const std::vector<std::pair<const char*, std::string>> cases = {
      {"envelope", "--grid $'3\\nx2'"},
      {"envelope", "--shard $'0\\n/2'"},
      {"envelope", fmt::format("--smoke --out $'{}/a\\nb/x' --aircraft $'{}/no\\nfile'",
                               folder.path().string(), folder.path().string())},
      {"robustness", "--only-case $'1\\n2'"},
      {"merge",
       fmt::format("--out {}/m $'{}/no\\nshard'", folder.path().string(), folder.path().string())},
  };
  for (const auto& [name, args] : cases) {
    const ShellRun r = run(folder, fmt::format("bash -c \"{} {}\"", program(name), args));
    INFO(name << " " << args << ": " << r.err);
    CHECK(r.exit_code != 0);
    CHECK(lines_of(r.err) == 1);
  }
}

// ---- readers ------------------------------------------------------------------------------------

TEST_CASE("reliability: every JSON read has a depth limit and no NUL byte", "[reliability]") {
  const TemporaryFolder folder;
  CHECK_NOTHROW(ctol::parse_json(
      std::string(ctol::kMaxJsonDepth, '[') + std::string(ctol::kMaxJsonDepth, ']'), "text"));
  CHECK_THROWS_WITH(ctol::parse_json(std::string(ctol::kMaxJsonDepth + 1, '[') +
                                         std::string(ctol::kMaxJsonDepth + 1, ']'),
                                     "text"),
                    Contains("nested deeper than"));
  CHECK_THROWS_WITH(ctol::parse_json(std::string("{\"a\": 1}\0garbage", 16), "text"),
                    Contains("NUL"));
  const auto deep = folder / "deep.json";
  std::ofstream(deep) << std::string(1000000, '[') << std::string(1000000, ']');
  CHECK_THROWS_AS(ctol::read_json(deep), ctol::InputError);
  // check with a --paper file nested 100,000 deep, and with a results file nested 10^6 deep.
  const auto paper = folder / "paper.json";
  std::ofstream(paper) << "{\"entries\": " << std::string(100000, '[') << std::string(100000, ']')
                       << "}";
  const ShellRun r =
      run(folder, fmt::format("{} --paper {} --results {} --out {}", program("check"),
                              paper.string(), folder.path().string(), folder.path().string()));
  CHECK(r.exit_code == 1);
  CHECK(lines_of(r.err) == 1);
  CHECK_THAT(r.err, Contains("nested deeper than"));
  const auto results = folder / "results";
  for (const char* name : {"model", "gains", "fig2", "fig5", "fig6", "slips"}) {
    std::filesystem::create_directories(results / name);
    std::filesystem::copy_file(deep, results / name / "metrics.json");
  }
  const ShellRun deep_results =
      run(folder, fmt::format("{} --results {} --out {}", program("check"), results.string(),
                              folder.path().string()));
  CHECK(deep_results.exit_code == 1);
  CHECK_THAT(deep_results.err, Contains("nested deeper than"));
}

TEST_CASE("reliability: the aircraft reader refuses a FIFO at once, and text after a NUL byte",
          "[reliability]") {
  const TemporaryFolder folder;
  const auto fifo = folder / "fifo";
  make_fifo(fifo);
  CHECK_THROWS_WITH(ctol::read_aircraft_file(fifo), Contains("not a regular file"));
  CHECK_THROWS_AS(ctol::read_aircraft_file(folder.path()), ctol::InputError);
  const ShellRun r =
      run(folder, fmt::format("timeout 60 {} --smoke --aircraft {} --out {}/out",
                              program("envelope"), fifo.string(), folder.path().string()));
  CHECK(r.exit_code != 124);  // not blocked until the timeout
  CHECK(r.exit_code != 0);
  CHECK(lines_of(r.err) == 1);

  const std::string valid = ctol::to_json(ctol::dc8_default()).dump(2);
  const auto good = folder / "good.json";
  std::ofstream(good, std::ios::binary) << valid;
  CHECK_NOTHROW(ctol::read_aircraft_file(good));
  const auto nul = folder / "nul.json";
  std::ofstream(nul, std::ios::binary) << valid << std::string(1, '\0') << "garbage";
  CHECK_THROWS_WITH(ctol::read_aircraft_file(nul), Contains("NUL"));
}

// ---- the restart file ------------------------------------------------------------------------

TEST_CASE("reliability: restart-file rows that are no rows of the shard are dropped when read",
          "[reliability]") {
  const TemporaryFolder folder;
  const SquaresStudy study(6);
  const auto partial = folder / "run.partial.jsonl";
  {
    std::ofstream out(partial, std::ios::binary);
    out << partial_header(study, "0/1") << "\n"
        << R"({"index":1.7,"square":2})"
        << "\n"
        << R"({"square":4})"
        << "\n"
        << R"({"index":-2,"square":4})"
        << "\n"
        << R"({"index":60,"square":3600})"
        << "\n"
        << R"({"index":2})"
        << "\n"
        << R"({"index":3,"square":9})"
        << "\n"
        << R"({"index":3,"square":9})"
        << "\n"
        << "[[[["
        << "\n"
        << R"({"index":4,"sq)";  // cut short by a kill
  }
  ctol::SweepOptions options;
  options.threads = 1;
  options.partial_file = partial;
  const ctol::SweepRows rows = ctol::run_sweep(study, options);
  CHECK(rows.resumed == 1);  // case 3, once
  CHECK(rows.dropped == 7);
  CHECK(rows.computed == 5);
  REQUIRE(rows.rows.size() == 6);
  for (std::size_t i = 0; i < 6; ++i) CHECK(rows.rows[i] == study.compute_row(i));
  // The file was written anew: the header and the good rows only.
  const std::string text = contents(partial);
  CHECK(lines_of(text) == 7);
  CHECK_THAT(text, !Contains("1.7"));
  // A rerun resumes every case.
  CHECK(ctol::run_sweep(study, options).resumed == 6);
}

TEST_CASE("reliability: a failed thread start is an error, not a terminate", "[reliability]") {
  if (!kCheckResourceLimits) return;
  const pid_t child = ::fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    // 1000 threads reserve 8 GB of stack address space; 2 GB of it are allowed.
    const rlimit limit{std::size_t{2} << 30, std::size_t{2} << 30};
    ::setrlimit(RLIMIT_AS, &limit);
    const SquaresStudy study(5000);
    ctol::SweepOptions options;
    options.threads = 1000;
    options.progress = false;
    try {
      ctol::run_sweep(study, options);
      std::_Exit(3);  // every thread started: the limit did not bite
    } catch (const ctol::Error& e) {
      std::_Exit(std::string(e.what()).find("cannot start worker thread") != std::string::npos ? 0
                                                                                               : 4);
    } catch (...) {
      std::_Exit(5);
    }
  }
  int status = 0;
  REQUIRE(::waitpid(child, &status, 0) == child);
  INFO("status " << status);
  REQUIRE(WIFEXITED(status));
  CHECK((WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 3));
  CHECK(WEXITSTATUS(status) != 3);
}

TEST_CASE("reliability: --out '.', 'D/.' and 'D/sub/..' put the restart file beside D",
          "[reliability]") {
  const TemporaryFolder folder;
  const std::string f = folder.path().string();
  std::filesystem::create_directories(folder / "D");
  for (const std::string& out : {f + "/D/.", f + "/D/sub/..", std::string(".")}) {
    const std::string in = out == "." ? f + "/D" : f;
    const ShellRun r = run(folder, fmt::format("cd {} && {} --smoke --grid 1x1 --out {}", in,
                                               program("envelope"), out));
    INFO(out << ": " << r.err);
    CHECK(r.exit_code == 0);
    CHECK(std::filesystem::exists(folder / "D" / "cells.csv"));
    CHECK(!std::filesystem::exists(folder / "D" / "..partial.jsonl"));
    CHECK(!std::filesystem::exists(folder / "D.partial.jsonl"));
  }
}

TEST_CASE(
    "reliability: a restart file left by a kill after the commit does not refuse the next "
    "run",
    "[reliability]") {
  const TemporaryFolder folder;
  const std::string f = folder.path().string();
  REQUIRE(run(folder, fmt::format("{} --smoke --grid 1x2 --out {}/D", program("envelope"), f))
              .exit_code == 0);
  // What a SIGTERM or SIGKILL right after the commit leaves: the restart file of that run.
  const json sweep = ctol::read_json(folder / "D" / "metrics.json")["sweep"];
  {
    std::ofstream partial(folder / "D.partial.jsonl", std::ios::binary);
    partial << json{{"ctol_sweep", 1},
                    {"study", "envelope"},
                    {"fingerprint", sweep["fingerprint"]},
                    {"shard", "0/1"},
                    {"cases", sweep["cases"]}}
                   .dump()
            << "\n";
    partial << contents(folder / "D" / "rows.jsonl");
  }
  const ShellRun other =
      run(folder, fmt::format("{} --smoke --grid 1x1 --out {}/D", program("envelope"), f));
  INFO(other.err);
  CHECK(other.exit_code == 0);
  CHECK(!std::filesystem::exists(folder / "D.partial.jsonl"));
  CHECK(lines_of(contents(folder / "D" / "rows.jsonl")) == 1);
  // A restart file of a run not committed there is kept, and refused as before.
  std::ofstream(folder / "D.partial.jsonl")
      << R"({"cases":4,"ctol_sweep":1,"fingerprint":"0","shard":"0/1","study":"envelope"})"
      << "\n";
  const ShellRun refused =
      run(folder, fmt::format("{} --smoke --grid 1x1 --out {}/D", program("envelope"), f));
  CHECK(refused.exit_code == 1);
  CHECK_THAT(refused.err, Contains("other settings"));
}

TEST_CASE("reliability: --smoke keeps every option given with it", "[reliability]") {
  const TemporaryFolder folder;
  const std::string f = folder.path().string();
  const ShellRun envelope =
      run(folder, fmt::format("{} --smoke --grid 1x1 --height-min 60 --height-max "
                              "70 --duration-min 21 --duration-max 22 --tail 2 "
                              "--out {}/e",
                              program("envelope"), f));
  REQUIRE(envelope.exit_code == 0);
  const json settings = ctol::read_json(folder / "e" / "metrics.json")["settings"];
  CHECK(settings["height_m"] == json({60.0, 70.0}));
  CHECK(settings["duration_s"] == json({21.0, 22.0}));
  CHECK(settings["tail_s"] == 2.0);
  const auto row_of = [&](const std::string& options) {
    const ShellRun r = run(folder, fmt::format("{} --smoke --ideal-only --only-case 1 {}",
                                               program("robustness"), options));
    REQUIRE(r.exit_code == 0);
    return json::parse(r.out);
  };
  const json plain = row_of("");
  const json seeded = row_of("--seed 7");
  CHECK(plain["factors"] != seeded["factors"]);
  const json sigma = row_of("--sigmas 0.3");
  CHECK(sigma["sigma"] == 0.3);
}

// ---- merge -----------------------------------------------------------------------------------

TEST_CASE("reliability: merge checks every field of a shard's metrics before using it",
          "[reliability]") {
  const TemporaryFolder folder;
  const SquaresStudy study(5);
  std::vector<std::filesystem::path> shards;
  for (std::size_t i = 0; i < 2; ++i) {
    ctol::SweepOptions options;
    options.shard = ctol::Shard{i, 2};
    shards.push_back(folder / fmt::format("shard{}", i));
    ctol::write_sweep_results(study, options.shard, ctol::run_sweep(study, options).rows,
                              shards.back());
  }
  const ctol::StudyFactory factory = [](const std::string&, const json& settings) {
    return std::make_unique<SquaresStudy>(settings.at("cases").get<std::size_t>());
  };
  ctol::merge_sweep_folders(shards, folder / "merged", factory);
  CHECK(lines_of(contents(folder / "merged" / "rows.jsonl")) == 5);
  const json original = ctol::read_json(shards[1] / "metrics.json");
  const auto edit = [&](const std::function<void(json&)>& change) {
    json metrics = original;
    change(metrics);
    ctol::write_json(shards[1] / "metrics.json", metrics);
    return [&] { ctol::merge_sweep_folders(shards, folder / "merged", factory); };
  };
  for (const auto& change : std::vector<std::function<void(json&)>>{
           [](json& m) { m["sweep"]["shard"]["count"] = 0; },
           [](json& m) { m["sweep"]["shard"]["count"] = -2; },
           [](json& m) { m["sweep"]["shard"]["count"] = 1.5; },
           [](json& m) { m["sweep"]["shard"]["index"] = 0; },
           [](json& m) { m["sweep"]["shard"]["index"] = 7; },
           [](json& m) { m["sweep"]["shard"].erase("fingerprint"); },
           [](json& m) { m["sweep"]["shard"] = "1/2"; },
           [](json& m) { m["sweep"]["cases"] = 6; },
           [](json& m) { m["sweep"]["rows"] = 9; },
           [](json& m) { m["sweep"]["study"] = 3; },
       }) {
    CHECK_THROWS_AS(edit(change)(), ctol::InputError);
  }
}

TEST_CASE("reliability: merge --smoke commits its folder whole and refuses a user's folder",
          "[reliability]") {
  const TemporaryFolder folder;
  std::filesystem::create_directories(folder / "notes");
  std::ofstream(folder / "notes" / "ideas.txt") << "mine\n";
  const ShellRun refused = run(
      folder, fmt::format("{} --smoke --out {}/notes", program("merge"), folder.path().string()));
  CHECK(refused.exit_code == 1);
  CHECK(lines_of(refused.err) == 1);
  CHECK(contents(folder / "notes" / "ideas.txt") == "mine\n");
  CHECK(!std::filesystem::exists(folder / "notes" / "whole"));
  CHECK(!std::filesystem::exists(folder / "notes" / "shard0"));
  const ShellRun fresh =
      run(folder, fmt::format("{} --smoke --out {}/m", program("merge"), folder.path().string()));
  INFO(fresh.err);
  CHECK(fresh.exit_code == 0);
  CHECK(std::filesystem::exists(folder / "m" / ctol::ResultFolder::kMarker));
  CHECK(std::filesystem::exists(folder / "m" / "merged" / "cells.csv"));
  CHECK(staging_folders_beside(folder / "m") == 0);
}

TEST_CASE("reliability: merge names a shard folder given twice as a repeat", "[reliability]") {
  const TemporaryFolder folder;
  const std::string f = folder.path().string();
  REQUIRE(run(folder, fmt::format("{} --smoke --out {}/m", program("merge"), f)).exit_code == 0);
  const ShellRun twice = run(
      folder, fmt::format("{} --out {}/out {}/m/shard0 {}/m/shard0", program("merge"), f, f, f));
  CHECK(twice.exit_code == 1);
  CHECK(lines_of(twice.err) == 1);
  CHECK_THAT(twice.err, Contains(fmt::format("merge: '{0}/m/shard0' is shard 0/2, as is "
                                             "'{0}/m/shard0': a shard given twice",
                                             f)));
  CHECK(!std::filesystem::exists(folder / "out"));
}

// ---- robustness: no level trim is a result ------------------------------------------------------

TEST_CASE("reliability: a perturbed aircraft with no level trim is a case of class no_trim",
          "[reliability]") {
  ctol::RobustnessSettings settings;
  settings.sigmas = {1.99};
  settings.samples = 8;
  settings.limited = false;
  const ctol::RobustnessStudy study(settings);
  std::vector<json> rows;
  std::size_t no_trim = 0;
  for (std::size_t i = 1; i < study.case_count(); ++i) {
    const json row = study.compute_row(i);  // never throws for want of a trim
    if (row["runs"]["feedback_only_ideal"]["class"] == "no_trim") {
      ++no_trim;
      CHECK(row["trim_theta_rad"].is_null());
      CHECK(!row["runs"]["feedback_only_ideal"]["message"].get<std::string>().empty());
    }
    rows.push_back(row);
  }
  CHECK(no_trim > 0);
  const json summary = study.summary(rows);
  CHECK(summary["per_sigma"]["feedback_only_ideal"][0]["classes"]["no_trim"] == no_trim);
  CHECK_THAT(study.table(rows), Contains("no_trim"));
}

// ---- MPI ---------------------------------------------------------------------------------------

#ifdef CTOL_HAVE_MPI
TEST_CASE("reliability: an error on one MPI rank ends every rank, printed once",
          "[reliability][mpi]") {
  const TemporaryFolder folder;
  const std::string f = folder.path().string();
  std::filesystem::create_directories(folder / "notes");
  std::ofstream(folder / "notes" / "ideas.txt") << "mine\n";
  std::ofstream(folder / "plain") << "a file\n";
  std::ofstream(folder / "other.partial.jsonl")
      << R"({"cases":4,"ctol_sweep":1,"fingerprint":"0","shard":"0/1","study":"envelope"})"
      << "\n";
  for (const std::string& out : {f + "/notes", f + "/plain", f + "/other"}) {
    const ShellRun r = run(
        folder, fmt::format("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                            "ASAN_OPTIONS=detect_leaks=0 timeout 120 {} --oversubscribe -np 2 {} "
                            "--mpi --smoke --grid 3x2 --out {}",
                            CTOL_MPIEXEC, program("envelope"), out));
    INFO(out << ": " << r.out << r.err);
    CHECK(r.exit_code == 1);  // 124 would be the timeout: a hang
    std::string err = r.err;
    const auto count = [&](const std::string& what) {
      std::size_t n = 0;
      for (std::size_t at = err.find(what); at != std::string::npos; at = err.find(what, at + 1))
        ++n;
      return n;
    };
    CHECK(count("envelope: error:") == 1);
  }
  CHECK(contents(folder / "notes" / "ideas.txt") == "mine\n");
}
#endif
