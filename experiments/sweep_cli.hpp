// The command line every sweep program shares (--threads, --shard, --mpi) and how it runs a
// study: threads or MPI ranks, the restart file, the results, what it prints. No model code.
// Header-only so that the build needs no new target; MPI parts only with CTOL_HAVE_MPI.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/sweep/sweep.hpp"
#include "experiment_common.hpp"
#ifdef CTOL_HAVE_MPI
#include "ctol/sweep/sweep_mpi.hpp"
#endif

namespace ctol::experiments {

struct SweepCommandLine {
  unsigned threads = 0;  // 0: every core (one per rank with --mpi)
  std::string shard_text = "0/1";
  bool mpi = false;
  bool pin = false;
  Shard shard;  // parsed from shard_text
};

// More threads than this are no use on any machine the suite runs on, and each reserves stack.
inline constexpr unsigned kMaxThreads = 1024;

inline void add_sweep_options(CLI::App& app, SweepCommandLine& sweep) {
  add_count_option(app, "--threads", sweep.threads,
                   "worker threads (default: every core; with --mpi: 1 per rank)", 1, kMaxThreads);
  app.add_option("--shard", sweep.shard_text,
                 "run only the cases with index = I (mod N), e.g. 0/4; merge the shards with "
                 "build/merge")
      ->capture_default_str();
  app.add_flag("--pin", sweep.pin, "bind worker thread i to CPU i (mpirun binds its ranks alike)");
  app.add_flag("--mpi", sweep.mpi,
               "spread the cases over MPI ranks (mpirun -np N ...); rank 0 writes the results");
}

// --only-case K: run case K of the study alone and print its row instead of the sweep. Named by
// the case index, the number every study program's rows and restart files know a case by.
inline CLI::Option* add_only_case_option(CLI::App& app, std::string& case_text) {
  return app.add_option("--only-case", case_text, "re-run case K alone and print its row")
      ->check(count_in(0, kMaxStudyCases - 1));
}

inline void print_error(const std::string& name, const std::string& what) {
  fmt::print(stderr, "{}: error: {}\n", name, one_line(what));
}

// The rank an MPI launcher gave this process (0 when none): before MPI_Init, only rank 0
// reports a bad command line, which every rank sees alike.
inline int launcher_rank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK"}) {
    if (const char* value = std::getenv(name)) return std::atoi(value);
  }
  return 0;
}

// Parses the command line. nullopt: go on and run. Otherwise the exit code: 0 after --help or a
// listing flag (--list-integrators), 2 after a bad command line (unknown option, bad value, a bad
// --shard or --threads), which is reported as one line on stderr.
inline std::optional<int> parse_sweep_command_line(int argc, char** argv, CLI::App& app,
                                                   SweepCommandLine& sweep) {
  std::vector<std::string> args = joined_shard_arguments(argc, argv);
  std::vector<char*> pointers;
  for (std::string& a : args) pointers.push_back(a.data());
  try {
    app.parse(static_cast<int>(pointers.size()), pointers.data());
    sweep.shard = parse_shard(sweep.shard_text);
#ifndef CTOL_HAVE_MPI
    if (sweep.mpi) {
      throw InputError("--mpi: this build has no MPI (OpenMPI was not found at configure time)");
    }
#endif
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::Success& e) {  // a listing flag (--list-integrators) has printed, exit 0
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    if (launcher_rank() == 0) print_error(app.get_name(), e.what());
    return kBadCommandLine;
  } catch (const InputError& e) {
    if (launcher_rank() == 0) print_error(app.get_name(), e.what());
    return kBadCommandLine;
  }
  return std::nullopt;
}

// A check of the parsed values that needs more than one option (a range, the size of the study):
// nullopt when `check` passes, else exit code 2 after the one line of its InputError.
inline std::optional<int> check_sweep_command_line(const std::string& name,
                                                   const std::function<void()>& check) {
  try {
    check();
    return std::nullopt;
  } catch (const InputError& e) {
    if (launcher_rank() == 0) print_error(name, e.what());
    return kBadCommandLine;
  }
}

// What a run needs before its work: the study (on every rank) and, on the rank that writes, a
// --out that can become a result folder and no restart file of a run already committed there.
// The error's text when any of it fails.
inline std::string prepare_sweep(bool writer, const std::filesystem::path& out,
                                 const std::function<std::unique_ptr<SweepStudy>()>& make_study,
                                 std::unique_ptr<SweepStudy>& study, SweepOptions& options) {
  try {
    options.partial_file = sweep_partial_file(out);
    if (writer) {
      check_result_folder_target(out);  // a bad --out fails before the work
      remove_committed_partial_file(out);
    }
    study = make_study();
    return {};
  } catch (const std::exception& e) {
    return e.what();
  }
}

// The options of run_sweep from the command line.
inline SweepOptions sweep_options_of(const SweepCommandLine& sweep) {
  SweepOptions options;
  options.threads = sweep.threads;
  options.shard = sweep.shard;
  options.pin_threads = sweep.pin;
  return options;
}

// After the work: the partial-file lines dropped, the commit, the line of counts and times,
// `report` and where the results went.
inline void commit_and_report(
    const std::string& name, const SweepCommandLine& sweep, const std::filesystem::path& out,
    const SweepStudy& study, const SweepRows& rows, const SweepOptions& options,
    const std::function<void(const SweepStudy&, const SweepRows&)>& report) {
  if (rows.dropped > 0) {
    fmt::print(stderr,
               "{}: {} lines of {} were no row of this run and were dropped; their cases "
               "ran again\n",
               name, rows.dropped, options.partial_file.string());
  }
  commit_sweep_results(study, sweep.shard, rows.rows, out, options.partial_file);
  fmt::print(
      "{}: {} cases of shard {} ({} resumed from the partial file, {} run) on {} {}{}: "
      "{:.1f} s wall, {:.1f} s CPU, {:.3g} cases/s\n",
      name, rows.rows.size(), to_string(sweep.shard), rows.resumed, rows.computed, rows.workers,
      rows.workers == 1 ? "thread" : "threads", sweep.mpi ? " over MPI ranks" : "", rows.wall_s,
      rows.cpu_s, rows.wall_s > 0.0 ? static_cast<double>(rows.computed) / rows.wall_s : 0.0);
  report(study, rows);
  fmt::print("  wrote {}\n", out.string());
}

// Runs `study` on threads (or MPI ranks), resuming from sweep_partial_file(out), commits the
// results to result folder `out` and then removes the partial file; `report` prints what the rows
// say (rank 0 only). Errors: one line on stderr, exit code 1; under MPI an error on any rank ends
// every rank with exit code 1 and the line printed once.
inline int run_sweep_program(
    int argc, char** argv, const std::string& name, const SweepCommandLine& sweep,
    const std::filesystem::path& out,
    const std::function<std::unique_ptr<SweepStudy>()>& make_study,
    const std::function<void(const SweepStudy&, const SweepRows&)>& report) {
  bool quiet = false;  // MPI ranks other than 0 leave the talking to rank 0
#ifdef CTOL_HAVE_MPI
  // Outlives the handlers below: MPI_Finalize waits for every rank, so the error line is out
  // before any rank exits (mpirun ends the whole job when one rank exits with an error).
  std::optional<MpiSession> session;
#endif
  try {
    SweepOptions options = sweep_options_of(sweep);
    SweepRows rows;
#ifdef CTOL_HAVE_MPI
    if (sweep.mpi) {
      session.emplace(argc, argv);
      quiet = session->rank() != 0;
    }
#else
    (void)argc;
    (void)argv;
#endif
    remove_staging_on_termination_signals();
    std::unique_ptr<SweepStudy> study;
    const std::string setup_error = prepare_sweep(!quiet, out, make_study, study, options);
#ifdef CTOL_HAVE_MPI
    if (session) {
      // Every rank learns of an error on any of them; the lowest such rank prints it.
      const int failing = session->first_failing_rank(!setup_error.empty());
      if (failing >= 0) {
        if (failing == session->rank()) print_error(name, setup_error);
        return kRunFailed;
      }
      std::optional<SweepRows> gathered = run_sweep_mpi(*session, *study, options);
      if (!gathered) return 0;
      rows = std::move(*gathered);
    }
#endif
    if (!setup_error.empty()) {
      print_error(name, setup_error);
      return kRunFailed;
    }
    if (!sweep.mpi) rows = run_sweep(*study, options);
    commit_and_report(name, sweep, out, *study, rows, options, report);
    return 0;
#ifdef CTOL_HAVE_MPI
  } catch (const QuietError&) {
    return kRunFailed;
#endif
  } catch (const std::exception& e) {
    if (!quiet) print_error(name, e.what());
    return kRunFailed;
  }
}

}  // namespace ctol::experiments
