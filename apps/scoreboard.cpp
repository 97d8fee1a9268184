// The suite's scoreboard (make scoreboard): ctol::scoreboard_main's program, with the source
// tree's scenarios/ as its default folder and, in a build with MPI, its cells over MPI ranks
// (--mpi).
#include <memory>

#include <nlohmann/json.hpp>

#include "ctol/scoreboard/scoreboard.hpp"
#include "ctol/scoreboard/scoreboard_program.hpp"
#ifdef CTOL_HAVE_MPI
#include "ctol/sweep/sweep_mpi.hpp"
#endif

namespace {

#ifdef CTOL_HAVE_MPI
class MpiRanks final : public ctol::ScoreboardRanks {
 public:
  MpiRanks(int& argc, char**& argv) : session_(argc, argv) {}
  int rank() const override { return session_.rank(); }
  int first_failing_rank(bool failed_here) const override {
    return session_.first_failing_rank(failed_here);
  }
  std::optional<ctol::SweepRows> run(const ctol::SweepStudy& study,
                                     const ctol::SweepOptions& options) const override {
    return ctol::run_sweep_mpi(session_, study, options);
  }

 private:
  ctol::MpiSession session_;
};

std::unique_ptr<ctol::ScoreboardRanks> start_mpi(int& argc, char**& argv) {
  return std::make_unique<MpiRanks>(argc, argv);
}
#endif

}  // namespace

int main(int argc, char** argv) {
#ifdef CTOL_HAVE_MPI
  return ctol::scoreboard_main(argc, argv, ctol::detail::default_scenario_folder(), start_mpi);
#else
  return ctol::scoreboard_main(argc, argv, ctol::detail::default_scenario_folder(), {});
#endif
}
