// The sweep programs as a user runs them: the same files for any number of threads, shards or
// MPI ranks, a kill and restart that ends with the same files, bad command lines refused with
// one line, and a perturbed aircraft that every experiment accepts.
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/model/aircraft.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "ctol/sweep/sweep.hpp"
#include "program_runs.hpp"

namespace {

struct Run {
  int exit_code;
  std::string out, err;
};

std::string contents(const std::filesystem::path& path) {
  return test_support::read_text(path);
}

// What two runs' results files must share: every byte, except metrics.json's provenance block
// (its date and command line name the run), which must be there.
std::string comparable(const std::filesystem::path& path) {
  if (path.filename() != "metrics.json") return contents(path);
  const nlohmann::json document = nlohmann::json::parse(contents(path));
  CHECK(document.contains(ctol::kProvenanceKey));
  return ctol::without_provenance(document).dump(2) + "\n";
}

// A folder of its own for each test of each process (ctest -j runs tests side by side).
std::filesystem::path scratch(const std::string& name) {
  const auto folder = std::filesystem::temp_directory_path() /
                      fmt::format("ctol_test_studies_{}_{}", ::getpid(), name);
  std::filesystem::remove_all(folder);
  std::filesystem::create_directories(folder);
  return folder;
}

Run run(const std::filesystem::path& folder, const std::string& command_line) {
  test_support::ProgramRun r = test_support::run_shell(folder, command_line);
  return {r.exit_code, std::move(r.stdout_text), std::move(r.stderr_text)};
}

std::string program(const char* name) {
  return fmt::format("{}/{}", CTOL_BINARY_DIR, name);
}

// A small envelope with every kind of cell, cheap enough to run several times.
const std::string kGrid =
    "--grid 4x3 --height-min 50 --height-max 2000 --duration-min 8 --duration-max 30 --tail 5";

void require_same_files(const std::filesystem::path& a, const std::filesystem::path& b,
                        const std::string& table) {
  for (const std::string& file : {std::string("rows.jsonl"), table, std::string("metrics.json")}) {
    INFO(a.string() << " vs " << b.string() << ": " << file);
    REQUIRE(std::filesystem::exists(a / file));
    REQUIRE(std::filesystem::exists(b / file));
    CHECK(comparable(a / file) == comparable(b / file));
  }
}

std::size_t lines_in(const std::filesystem::path& path) {
  const std::string text = contents(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

}  // namespace

TEST_CASE("studies: envelope and robustness give the same files for 1 and 2 threads", "[studies]") {
  const auto folder = scratch("threads");
  for (const unsigned threads : {1u, 2u}) {
    const Run e =
        run(folder, fmt::format("{} {} --threads {} --out {}/envelope{}", program("envelope"),
                                kGrid, threads, folder.string(), threads));
    INFO(e.err);
    REQUIRE(e.exit_code == 0);
    CHECK_THAT(e.out, Catch::Contains(fmt::format("on {} thread", threads)));
    const Run r =
        run(folder, fmt::format("{} --smoke --threads {} --out {}/robustness{}",
                                program("robustness"), threads, folder.string(), threads));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
  }
  require_same_files(folder / "envelope1", folder / "envelope2", "cells.csv");
  require_same_files(folder / "robustness1", folder / "robustness2", "samples.csv");
  CHECK(!std::filesystem::exists(folder / "envelope1.partial.jsonl"));
  CHECK(std::filesystem::exists(folder / "envelope1" / ctol::ResultFolder::kMarker));
  CHECK(lines_in(folder / "envelope1" / "cells.csv") == 1 + 12);
  std::filesystem::remove_all(folder);
}

TEST_CASE("studies: two shards merged are the unsharded files, byte for byte", "[studies]") {
  const auto folder = scratch("shards");
  const std::string f = folder.string();
  REQUIRE(
      run(folder, fmt::format("{} {} --out {}/whole", program("envelope"), kGrid, f)).exit_code ==
      0);
  for (int i = 0; i < 2; ++i) {
    const Run r = run(folder, fmt::format("{} {} --shard {}/2 --out {}/shard{}",
                                          program("envelope"), kGrid, i, f, i));
    INFO(r.err);
    REQUIRE(r.exit_code == 0);
    CHECK(lines_in(folder / fmt::format("shard{}", i) / "rows.jsonl") == 6);
  }
  const Run m =
      run(folder, fmt::format("{} --out {}/merged {}/shard1 {}/shard0", program("merge"), f, f, f));
  INFO(m.err);
  REQUIRE(m.exit_code == 0);
  require_same_files(folder / "whole", folder / "merged", "cells.csv");
  // One shard alone is not the whole sweep.
  const Run half = run(folder, fmt::format("{} --out {}/half {}/shard0", program("merge"), f, f));
  CHECK(half.exit_code == 1);
  CHECK_THAT(half.err, Catch::Contains("1 of 2 shards"));
  std::filesystem::remove_all(folder);
}

TEST_CASE("studies: a sweep killed midway and rerun ends with the uninterrupted files",
          "[studies]") {
  const auto folder = scratch("kill");
  const std::string grid =
      "--grid 8x8 --height-min 50 --height-max 1000 --duration-min 8 --duration-max 30 --tail 5";
  REQUIRE(run(folder, fmt::format("{} {} --threads 1 --out {}/reference", program("envelope"), grid,
                                  folder.string()))
              .exit_code == 0);
  const auto out = folder / "killed";
  const std::string command = fmt::format("exec {} {} --threads 1 --out {} > /dev/null 2>&1",
                                          program("envelope"), grid, out.string());
  const pid_t pid = ::fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill it once a few rows are in the partial file (header + 5 rows), however long that takes;
  // a loaded machine may let the run go to its end between two looks.
  const auto partial = ctol::sweep_partial_file(out);
  bool killed = false, ended = false;
  int status = 0;
  while (!killed && !ended) {
    if (std::filesystem::exists(partial) && lines_in(partial) >= 6) {
      ::kill(pid, SIGKILL);
      killed = true;
    } else {
      ended = ::waitpid(pid, &status, WNOHANG) == pid;
      if (!ended) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  if (ended) {
    WARN("the run ended before it was seen with 5 rows: nothing was killed");
    std::filesystem::remove_all(folder);
    return;
  }
  ::waitpid(pid, &status, 0);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(!std::filesystem::exists(out / "cells.csv"));  // nothing committed by a killed run
  const std::size_t done = lines_in(partial) - 1;
  const Run rerun = run(
      folder, fmt::format("{} {} --threads 2 --out {}", program("envelope"), grid, out.string()));
  INFO(rerun.err);
  REQUIRE(rerun.exit_code == 0);
  CHECK_THAT(rerun.out, Catch::Contains(fmt::format("({} resumed", done)));
  CHECK(done >= 5);
  CHECK(done < 64);
  require_same_files(folder / "reference", out, "cells.csv");
  std::filesystem::remove_all(folder);
}

TEST_CASE("studies: bad --shard, --grid and --threads are refused with one line, exit 2",
          "[studies]") {
  const auto folder = scratch("bad");
  for (const char* name : {"envelope", "robustness"}) {
    for (const char* bad : {"--shard 3/2", "--shard -1/2", "--shard 1/0", "--shard x",
                            "--shard=-1/2", "--threads 0", "--no-such-option"}) {
      const Run r =
          run(folder, fmt::format("{} {} --out {}/out", program(name), bad, folder.string()));
      INFO(name << " " << bad << ": " << r.err);
      CHECK(r.exit_code == 2);
      CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
      CHECK_THAT(r.err, Catch::StartsWith(std::string(name) + ": error: "));
    }
  }
  const Run grid =
      run(folder, fmt::format("{} --grid 6by5 --out {}/out", program("envelope"), folder.string()));
  CHECK(grid.exit_code == 2);
  CHECK(std::count(grid.err.begin(), grid.err.end(), '\n') == 1);
  CHECK(!std::filesystem::exists(folder / "out"));
  // A partial file of other settings: one line, exit 1, nothing written.
  std::ofstream(folder / "other.partial.jsonl")
      << R"({"cases":4,"ctol_sweep":1,"fingerprint":"0","shard":"0/1","study":"envelope"})"
      << "\n";
  const Run other =
      run(folder, fmt::format("{} --smoke --out {}/other", program("envelope"), folder.string()));
  CHECK(other.exit_code == 1);
  CHECK(std::count(other.err.begin(), other.err.end(), '\n') == 1);
  CHECK_THAT(other.err, Catch::Contains("other settings"));
  CHECK(!std::filesystem::exists(folder / "other" / "cells.csv"));
  // A folder no run wrote is refused before any case runs: it would be replaced whole.
  std::filesystem::create_directories(folder / "notes");
  std::ofstream(folder / "notes" / "ideas.txt") << "mine\n";
  const Run notes =
      run(folder, fmt::format("{} --smoke --out {}/notes", program("robustness"), folder.string()));
  CHECK(notes.exit_code == 1);
  CHECK(std::count(notes.err.begin(), notes.err.end(), '\n') == 1);
  CHECK_THAT(notes.err, Catch::Contains("which no run of the suite wrote"));
  CHECK_THAT(notes.out, !Catch::Contains("cases of shard"));
  CHECK(std::filesystem::exists(folder / "notes" / "ideas.txt"));
  std::filesystem::remove_all(folder);
}

TEST_CASE("studies: a robustness sample re-runs alone, its aircraft is a valid aircraft file",
          "[studies]") {
  const auto folder = scratch("sample");
  const std::string f = folder.string();
  REQUIRE(run(folder, fmt::format("{} --smoke --ideal-only --out {}/run", program("robustness"), f))
              .exit_code == 0);
  std::vector<nlohmann::json> rows;
  {
    std::ifstream in(folder / "run" / "rows.jsonl");
    for (std::string line; std::getline(in, line);) rows.push_back(nlohmann::json::parse(line));
  }
  REQUIRE(rows.size() == 7);
  const Run alone =
      run(folder, fmt::format("{} --smoke --ideal-only --only-case 6", program("robustness")));
  INFO(alone.err);
  REQUIRE(alone.exit_code == 0);
  CHECK(nlohmann::json::parse(alone.out) == rows[6]);

  const auto file = folder / "case6.json";
  const Run written = run(folder, fmt::format("{} --smoke --write-aircraft 6 {}",
                                              program("robustness"), file.string()));
  INFO(written.err);
  REQUIRE(written.exit_code == 0);
  const ctol::AircraftData aircraft = ctol::read_aircraft_file(file);
  CHECK(aircraft.CL_alpha.value ==
        ctol::dc8_default().CL_alpha.value * rows[6]["factors"]["CL_alpha"].get<double>());
  CHECK(aircraft.Cm_q.value ==
        ctol::dc8_default().Cm_q.value * rows[6]["factors"]["Cm_q"].get<double>());
  // Every experiment accepts it.
  for (const char* other : {"model", "fig6"}) {
    const Run r = run(folder, fmt::format("{} --smoke --aircraft {} --out {}/{}", program(other),
                                          file.string(), f, other));
    INFO(other << ": " << r.err);
    CHECK(r.exit_code == 0);
  }
  // A case past the last is a bad command line.
  CHECK(run(folder, fmt::format("{} --smoke --only-case 7", program("robustness"))).exit_code == 2);
  // The option has one name in every study program.
  CHECK(run(folder, fmt::format("{} --smoke --only-sample 6", program("robustness"))).exit_code ==
        2);
  std::filesystem::remove_all(folder);
}

#ifdef CTOL_HAVE_MPI
TEST_CASE("studies: MPI with 2 ranks gives the files of --threads 1", "[studies][mpi]") {
  const auto folder = scratch("mpi");
  const std::string f = folder.string();
  REQUIRE(
      run(folder, fmt::format("{} {} --threads 1 --out {}/threads", program("envelope"), kGrid, f))
          .exit_code == 0);
  // As root mpirun needs to be told twice; two slots on a machine that may report fewer; leak
  // checks of a sanitizer build would flag OpenMPI's own allocations.
  const Run r = run(folder, fmt::format("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                                        "ASAN_OPTIONS=detect_leaks=0 {} --oversubscribe -np 2 {} "
                                        "--mpi {} --out {}/mpi",
                                        CTOL_MPIEXEC, program("envelope"), kGrid, f));
  INFO(r.out << r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("on 2 threads over MPI ranks"));
  require_same_files(folder / "threads", folder / "mpi", "cells.csv");
  std::filesystem::remove_all(folder);
}
#endif
