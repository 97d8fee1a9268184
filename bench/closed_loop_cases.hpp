// The two 120 s closed-loop runs the benchmarks time, read from the figures' scenario files:
// Fig 2 (feedback only, speed step 100 -> 130 m/s, printed gains, level trim at 100 m/s) and
// Fig 6 (feedforward + feedback, paper initial state). Every use of simulate_closed_loop and of the
// registered controllers in bench/ is in closed_loop_cases.cpp, so a change of that API is made
// there once.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/simulation/ode_integrator.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol::bench {

const ScaledModel& dc8_model();

enum class ClosedLoopCase {
  feedback_only,  // scenarios/fig2.json, flown by feedback_only
  feedforward,    // scenarios/fig6.json, flown by feedforward_feedback
};
std::string to_string(ClosedLoopCase c);

// Everything one case needs, built once (the feedforward case runs the stable inversion here).
class ClosedLoopRun {
 public:
  explicit ClosedLoopRun(ClosedLoopCase which);
  ~ClosedLoopRun();
  ClosedLoopRun(const ClosedLoopRun&) = delete;
  ClosedLoopRun& operator=(const ClosedLoopRun&) = delete;

  SimulationResult run(const OdeOptions& ode, double duration_s = 120.0,
                       double output_step_s = 0.01, SampleRecord record = SampleRecord::full) const;

  struct Parts;

 private:
  std::unique_ptr<Parts> parts_;
};

// A batch of NOE manoeuvres of the paper's kind at 130 m/s, each flown from the printed start by
// the paper's Fig 6 controller with its own stable inversion, judged by a specification without
// limits: what a falsification campaign or an envelope does run after run.
struct NoeBatchCase {
  double height_m = 250.0;
  double duration_s = 120.0;
};
// `count` cases over heights 100-400 m and durations 60-150 s (a grid walked in a fixed order).
std::vector<NoeBatchCase> noe_batch(std::size_t count);
// Flies every case of `batch` on `threads` worker threads (the design, the inversion, the flight
// and its verdict each); returns how many passed.
std::size_t fly_noe_batch(const std::vector<NoeBatchCase>& batch, unsigned threads);

// The total error sqrt(e_X^2 + e_Z^2) (m) at every output sample.
std::vector<double> total_error(const SimulationResult& result);

// max |a_i - b_i| over two total-error trajectories on the same grid.
double max_deviation(const std::vector<double>& a, const std::vector<double>& b);

// CPU time of this process, seconds (timings of one process, interleaved: docs/performance.md).
double process_cpu_seconds();

// The 1-minute load average from /proc/loadavg (-1 if unreadable).
double load_average();

}  // namespace ctol::bench
