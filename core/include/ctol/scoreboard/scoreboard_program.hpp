// The scoreboard program with its cells spread over MPI ranks (--mpi). The core has no MPI: a
// program built with it (the suite's `scoreboard`) lends the program its ranks through
// ScoreboardRanks; ctol::scoreboard_main, which has none, refuses --mpi.
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>

#include "ctol/sweep/sweep.hpp"

namespace ctol {

// An MPI session as the scoreboard program uses it (sweep_mpi.hpp: MpiSession, run_sweep_mpi).
class ScoreboardRanks {
 public:
  virtual ~ScoreboardRanks() = default;
  virtual int rank() const = 0;
  // Collective: the lowest rank that failed, or -1.
  virtual int first_failing_rank(bool failed_here) const = 0;
  // Collective: the study's rows on rank 0, nullopt on the others; an error on any rank stops
  // every rank.
  virtual std::optional<SweepRows> run(const SweepStudy& study,
                                       const SweepOptions& options) const = 0;
};

// Starts MPI (its MPI_Init may take its own arguments out of argc and argv).
using ScoreboardRanksFactory =
    std::function<std::unique_ptr<ScoreboardRanks>(int& argc, char**& argv)>;

// The scoreboard program (scoreboard.hpp) whose --mpi runs on the ranks `start_ranks` starts;
// without it --mpi is a bad command line.
int scoreboard_main(int argc, char** argv, const std::filesystem::path& default_scenario_folder,
                    const ScoreboardRanksFactory& start_ranks);

}  // namespace ctol
