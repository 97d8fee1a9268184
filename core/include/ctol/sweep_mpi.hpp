// The sweep engine across MPI ranks: rank 0 keeps the work queue and the partial file and
// gathers the rows; every rank (rank 0 too, between its messages) computes cases with
// `SweepOptions::threads` threads. Built only when MPI was found at configure time
// (CTOL_HAVE_MPI, library ctol_sweep_mpi); the core itself never needs MPI. This header does
// not include <mpi.h>.
#pragma once

#include <optional>

#include "ctol/sweep.hpp"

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
  // Ends every rank at once (MPI_Abort), for an error that leaves the queue unserved.
  [[noreturn]] static void abort(int code);

 private:
  int rank_ = 0, size_ = 1;
};

// Collective: every rank calls it with the same study and options (0 threads means 1 per rank
// here). Dynamic queue: each worker thread of each rank asks rank 0 for one case index at a
// time and returns its row with the next request. Rows on rank 0 (sorted by index, the same as
// run_sweep's), nullopt on the others. An error on rank 0 before the work starts (a partial file
// of other settings) is thrown on rank 0 and ends the others with an Error as well.
std::optional<SweepRows> run_sweep_mpi(const MpiSession& session, const SweepStudy& study,
                                       const SweepOptions& options);

}  // namespace ctol
