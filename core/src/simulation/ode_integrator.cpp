// integrate_ode: checks the arguments and hands them to the method's driver (ode_sundials.cpp for
// CVODE and ARKODE, ode_dop853.cpp); the pieces every driver shares.
#include "ctol/simulation/ode_integrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "ctol/foundation/errors.hpp"
#include "ode_integrator_internal.hpp"

namespace ctol {
namespace ode_internal {

double time_tolerance(const OdeProblem& p) {
  const double t_end = p.output_times.back();
  return 16.0 * std::numeric_limits<double>::epsilon() *
         std::max({std::abs(p.t0), std::abs(t_end), t_end - p.t0});
}

std::vector<double> segment_stops(const OdeProblem& p, double tiny) {
  const double t_end = p.output_times.back();
  std::vector<double> stops;
  double last = p.t0;
  for (const double b : p.breakpoints) {
    if (b > last + tiny && b < t_end - tiny) {
      stops.push_back(b);
      last = b;
    }
  }
  stops.push_back(t_end);
  return stops;
}

bool check_finite(std::span<const double> values, bool in_state, double t, NonFiniteValue& record) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      if (!record.found) record = {true, in_state, i, t, values[i]};
      return false;
    }
  }
  return true;
}

std::string format_number(double x) {
  std::ostringstream out;
  out.precision(15);
  out << x;
  return out.str();
}

std::string format_state(std::span<const double> y) {
  std::ostringstream out;
  out.precision(15);
  out << '[';
  for (std::size_t i = 0; i < y.size(); ++i) out << (i ? ", " : "") << y[i];
  out << ']';
  return out.str();
}

void throw_integration_error(const std::string& solver, double t, const std::string& flag,
                             const NonFiniteValue& bad, const std::string& solver_message,
                             std::span<const double> y) {
  std::ostringstream out;
  out.precision(15);
  out << solver << " failed at t = " << t << " (" << flag << ')';
  if (bad.found) {
    out << ": "
        << (bad.in_state ? "f was called with non-finite y[" : "f returned non-finite dydt[")
        << bad.index << "] = " << bad.value << " at t = " << bad.t;
  }
  if (!solver_message.empty()) out << "; " << solver_message;
  out << "; state y = " << format_state(y);
  throw SimulationError(out.str());
}

}  // namespace ode_internal

namespace {

using ode_internal::format_number;

void validate_times(double t0, std::span<const double> output_times,
                    std::span<const double> breakpoints) {
  auto fail = [](const std::string& what) { throw InputError("integrate_ode: " + what); };
  if (!std::isfinite(t0)) fail("t0 is not finite");
  if (output_times.empty()) fail("no output times");
  for (std::size_t i = 0; i < output_times.size(); ++i) {
    if (!std::isfinite(output_times[i]))
      fail("output time " + std::to_string(i) + " is not finite");
    if (i == 0 ? output_times[0] < t0 : output_times[i] <= output_times[i - 1])
      fail("output time " + std::to_string(i) + " (" + format_number(output_times[i]) +
           (i == 0 ? ") is before t0" : ") does not increase"));
  }
  for (std::size_t i = 0; i < breakpoints.size(); ++i) {
    if (!std::isfinite(breakpoints[i])) fail("breakpoint " + std::to_string(i) + " is not finite");
    if (i > 0 && breakpoints[i] <= breakpoints[i - 1])
      fail("breakpoint " + std::to_string(i) + " does not increase");
  }
}

void validate_options(const OdeOptions& options) {
  auto fail = [](const std::string& what) { throw InputError("integrate_ode: " + what); };
  const double rtol = options.relative_tolerance;
  const double atol = options.absolute_tolerance;
  if (!(rtol > 0.0 && rtol < 1.0)) fail("relative tolerance must be in (0, 1)");
  if (!(atol > 0.0 && std::isfinite(atol))) fail("absolute tolerance must be positive and finite");
  if (options.max_steps_between_outputs <= 0) fail("max_steps_between_outputs must be positive");
  if (!(options.max_step >= 0.0 && std::isfinite(options.max_step)))
    fail("max_step must be >= 0 (0 = no limit) and finite");
  switch (options.method) {
    case OdeMethod::adams:
    case OdeMethod::bdf:
    case OdeMethod::arkode_erk:
    case OdeMethod::dop853:
    case OdeMethod::verner7:
      break;
    default:
      fail("unknown method");
  }
  const int top_order = options.method == OdeMethod::bdf ? 5 : 12;
  if (options.max_order < 0 || options.max_order > top_order)
    fail("max_order must be 0 (default) or 1.." + std::to_string(top_order));
  if (options.linear_solver_setup_frequency < 0 || options.jacobian_evaluation_frequency < 0)
    fail("linear-solver setup and Jacobian frequencies must be >= 0 (0 = default)");
  if (options.erk_table != ErkTable::dormand_prince_7_4_5 &&
      options.erk_table != ErkTable::fehlberg_13_7_8)
    fail("unknown ERK table");
  if (options.interpolant != OdeInterpolant::method &&
      options.interpolant != OdeInterpolant::free && options.interpolant != OdeInterpolant::hermite)
    fail("unknown interpolant");
  if (options.interpolant != OdeInterpolant::method && options.method != OdeMethod::verner7)
    fail("the free and Hermite interpolants are verner7's only");
}

void validate(const ode_internal::OdeProblem& p) {
  auto fail = [](const std::string& what) { throw InputError("integrate_ode: " + what); };
  if (p.dimension == 0) fail("dimension is 0");
  if (p.dimension > static_cast<std::size_t>(std::numeric_limits<long>::max()))
    fail("dimension too large");
  if (!*p.f) fail("the right-hand side function is empty");
  if (p.y0.size() != p.dimension)
    fail("y0 has " + std::to_string(p.y0.size()) + " entries, the dimension is " +
         std::to_string(p.dimension));
  for (std::size_t i = 0; i < p.y0.size(); ++i)
    if (!std::isfinite(p.y0[i])) fail("y0[" + std::to_string(i) + "] is not finite");
  validate_times(p.t0, p.output_times, p.breakpoints);
  validate_options(*p.options);
}

}  // namespace

std::string describe(const OdeOptions& options) {
  switch (options.method) {
    case OdeMethod::adams:
    case OdeMethod::bdf: {
      std::string name = options.method == OdeMethod::adams ? "cvode-adams" : "cvode-bdf";
      if (options.nonlinear_solver == OdeNonlinearSolver::fixed_point) name += "-fixed-point";
      if (options.max_order > 0) name += "-maxord" + std::to_string(options.max_order);
      if (options.linear_solver_setup_frequency > 0)
        name += "-lsetup" + std::to_string(options.linear_solver_setup_frequency);
      if (options.jacobian_evaluation_frequency > 0)
        name += "-jacfreq" + std::to_string(options.jacobian_evaluation_frequency);
      return name;
    }
    case OdeMethod::arkode_erk:
      switch (options.erk_table) {
        case ErkTable::dormand_prince_7_4_5:
          return "arkode-dormand-prince-7-4-5";
        case ErkTable::fehlberg_13_7_8:
          return "arkode-fehlberg-13-7-8";
      }
      return "arkode-?";
    case OdeMethod::dop853:
      return "dop853";
    case OdeMethod::verner7:
      switch (options.interpolant) {
        case OdeInterpolant::free:
          return "verner7-free";
        case OdeInterpolant::hermite:
          return "verner7-hermite";
        case OdeInterpolant::method:
          break;
      }
      return "verner7";
  }
  return "?";
}

OdeStatistics integrate_ode(std::size_t dimension, const OdeRightHandSide& f, double t0,
                            std::span<const double> y0, std::span<const double> output_times,
                            std::span<const double> breakpoints, const OdeObserver& observer,
                            const OdeOptions& options) {
  const ode_internal::OdeProblem problem{dimension,    &f,          t0,        y0,
                                         output_times, breakpoints, &observer, &options};
  validate(problem);
  switch (options.method) {
    case OdeMethod::arkode_erk:
      return ode_internal::integrate_arkode_erk(problem);
    case OdeMethod::dop853:
      return ode_internal::integrate_dop853(problem);
    case OdeMethod::verner7:
      return ode_internal::integrate_verner7(problem);
    default:
      return ode_internal::integrate_cvode(problem);
  }
}

}  // namespace ctol
