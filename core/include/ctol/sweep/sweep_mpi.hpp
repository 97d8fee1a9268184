// The sweep engine across MPI ranks: rank 0 keeps the work queue and the partial file and
// gathers the rows; every rank (rank 0 too, between its messages) computes cases with
// `SweepOptions::threads` threads. Built only when MPI was found at configure time
// (CTOL_HAVE_MPI, library ctol_sweep_mpi); the core itself never needs MPI. This header does
// not include <mpi.h>.
#pragma once

#include <optional>

#include "ctol/foundation/errors.hpp"
#include "ctol/sweep/sweep_run.hpp"
#include "ctol/sweep/sweep_study.hpp"

namespace ctol {

// MPI_Init_thread (funneled: only the thread that called it talks MPI) and MPI_Finalize.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  // Collective: every rank says whether it failed; the lowest rank that did, or -1. Lets the
  // ranks agree to stop together (each returns, MPI_Finalize ends them) instead of one rank
  // leaving the others waiting in a collective call it never reaches.
  int first_failing_rank(bool failed_here) const;
  // Ends every rank at once (MPI_Abort), for an error that leaves the queue unserved.
  [[noreturn]] static void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
};

// Collective: every rank calls it with the same study and options (0 threads means 1 per rank
// here). Dynamic queue: each worker thread of each rank asks rank 0 for one case index at a
// time and returns its row with the next request. Rows on rank 0 (sorted by index, the same as
// run_sweep's), nullopt on the others. Any error, on any rank, before or during the work, stops
// every rank: rank 0 hands out no more cases, waits for the cases under way, and throws the
// first error (its message names the rank it came from); the other ranks throw a QuietError,
// which they do not print, so that the message is printed once.
class QuietError : public Error {
 public:
  QuietError() : Error("stopped by an error on another rank") {}
};
std::optional<SweepRows> run_sweep_mpi(const MpiSession& session, const SweepStudy& study,
                                       const SweepOptions& options);

}  // namespace ctol
