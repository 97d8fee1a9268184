// What the integrators behind integrate_ode share (private to core/src/simulation): the segments
// between breakpoints, the checks of f's values, and the failure messages. The drivers:
// ode_sundials.cpp (CVODE and ARKODE), and explicit_runge_kutta.hpp for ode_dop853.cpp and
// ode_verner.cpp.
#pragma once

#include <algorithm>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "ctol/foundation/errors.hpp"
#include "ctol/simulation/ode_integrator.hpp"

namespace ctol::ode_internal {

// The arguments of integrate_ode, validated.
struct OdeProblem {
  std::size_t dimension = 0;
  const OdeRightHandSide* f = nullptr;
  double t0 = 0.0;
  std::span<const double> y0;
  std::span<const double> output_times;
  std::span<const double> breakpoints;
  const OdeObserver* observer = nullptr;  // may hold an empty function
  const OdeOptions* options = nullptr;
};

// Times closer than this count as equal: an output or breakpoint that close to the current time
// counts as reached (CVODE refuses to step over shorter intervals, CV_TOO_CLOSE).
double time_tolerance(const OdeProblem& problem);

// Where every method stops and restarts: the breakpoints that matter (more than `tiny` after the
// previous stop and before the end), then the last output time.
std::vector<double> segment_stops(const OdeProblem& problem, double tiny);

// The first non-finite value that reached or left f, recorded without throwing (the SUNDIALS
// callbacks must not throw); the message is formatted after the solver has returned.
struct NonFiniteValue {
  bool found = false;
  bool in_state = false;  // y passed to f (true) or dydt returned by f (false)
  std::size_t index = 0;
  double t = 0.0;
  double value = 0.0;
};
// Records the first non-finite entry of `values` (if none was recorded yet); true if all finite.
bool check_finite(std::span<const double> values, bool in_state, double t, NonFiniteValue& record);

std::string format_number(double x);
std::string format_state(std::span<const double> y);

// "<solver> failed at t = <t> (<flag>)[: f returned non-finite ...][; <message>]; state y = [...]"
[[noreturn]] void throw_integration_error(const std::string& solver, double t,
                                          const std::string& flag, const NonFiniteValue& bad,
                                          const std::string& solver_message,
                                          std::span<const double> y);

// For the explicit drivers: a step too long for the closed loop can reach, in its stages or at
// its end, a state where f is undefined (the control transform has no solution there) while the
// solution itself stays where f is defined. Such a step is retried 4 times shorter, as CVODE does
// for a recoverable failure of f (ETACF 0.25, MXNCF 10), and the steps after it stay that short
// until the solution has passed the end of the first step that failed: then that failure was the
// step's. If `max_rejections` happen before, the solution itself runs into the edge of the domain
// within that step, and the last failure stands, at a time within 4^-9 of that step of the edge.
class DomainRetry {
 public:
  static constexpr double shrink = 0.25;
  static constexpr int max_rejections = 10;

  // Runs `evaluation` for the step [t, t + h]: true when it succeeded, false when it met a state
  // outside the domain of f and the step is to be retried with retry_step(). Rethrows any other
  // error, and the failure that stands.
  template <class Evaluation>
  bool within_domain(double t, double h, Evaluation&& evaluation, OdeStatistics& statistics) {
    try {
      evaluation();
      return true;
    } catch (const SimulationError& e) {
      if (e.kind() != SimulationFailure::transform_infeasible) throw;
      if (rejections_ == 0) failure_end_ = t + h;
      if (++rejections_ >= max_rejections) throw;
      ++statistics.domain_rejections;
      cap_ = shrink * h;
      return false;
    }
  }

  double retry_step() const { return cap_; }

  // The step after an accepted one that ended at t_new, of the size `next` the error asks for.
  double next_step(double t_new, double next) {
    if (rejections_ > 0 && t_new >= failure_end_) rejections_ = 0;
    return rejections_ > 0 ? std::min(next, cap_) : next;
  }

 private:
  int rejections_ = 0;        // since the first step that left the domain, while it lasts
  double failure_end_ = 0.0;  // where that step would have ended
  double cap_ = 0.0;          // the longest step while it lasts
};

OdeStatistics integrate_cvode(const OdeProblem& problem);
OdeStatistics integrate_arkode_erk(const OdeProblem& problem);
OdeStatistics integrate_dop853(const OdeProblem& problem);
OdeStatistics integrate_verner7(const OdeProblem& problem);

}  // namespace ctol::ode_internal
