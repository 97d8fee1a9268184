// Running a study's cases on every core of one machine: how (threads, shard, restart file) and
// what comes back (the rows, with what the run cost).
#pragma once

#include <cstddef>
#include <filesystem>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/sweep/shard.hpp"
#include "ctol/sweep/sweep_study.hpp"

namespace ctol {

struct SweepOptions {
  unsigned threads = 0;  // 0: std::thread::hardware_concurrency()
  Shard shard;
  // Restart file: rows are appended (one line each, written at once) as they finish; a rerun
  // with the same settings and shard skips them. Empty: none.
  std::filesystem::path partial_file;
  bool progress = true;  // a progress line on stderr (rate, ETA), only when it is a terminal
  // Bind worker i to the i-th CPU the process may use (as mpirun binds ranks to cores). On a
  // machine shared with other jobs this can decide the share of the CPU a sweep gets.
  bool pin_threads = false;
};

struct SweepRows {
  std::vector<nlohmann::json> rows;  // the shard's rows, sorted by index
  std::size_t resumed = 0;           // read from the partial file
  std::size_t computed = 0;          // run now
  std::size_t dropped = 0;           // lines of the partial file that were no row of the shard
  unsigned workers = 0;              // threads (or threads x ranks) that ran them
  double wall_s = 0.0;
  double cpu_s = 0.0;  // of this process, all threads
};

// Runs the shard's cases on `threads` workers (std::thread, each taking the next case from an
// atomic counter), storing every row by case index. The first error of a worker stops the
// others and is rethrown; the rows done so far stay in the partial file. A worker thread that
// cannot be started (no memory, a process limit) is an Error after the others have stopped.
// A restart-file row that is not a row of this study's shard (no unsigned integer "index", an
// index out of range, of another shard or given twice, a row the study's table cannot read) is
// dropped when the file is read, counted in `dropped`, and its case runs again.
SweepRows run_sweep(const SweepStudy& study, const SweepOptions& options = {});

}  // namespace ctol
