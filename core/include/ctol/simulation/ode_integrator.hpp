// Generic ODE integration for the closed-loop simulations, with a run-time choice of method:
// SUNDIALS CVODE (Adams or BDF, dense Newton or fixed point), SUNDIALS ARKODE explicit
// Runge-Kutta, or the suite's own Dormand-Prince 8(5,3) and Verner 7(6) with dense output
// (docs/performance.md compares them). The SUNDIALS types stay in core/src: users need none.
#pragma once

#include <cstddef>
#include <functional>
#include <span>
#include <string>

namespace ctol {

enum class OdeMethod {
  adams,       // CVODE Adams-Moulton, orders 1-12: the figures' integrator
  bdf,         // CVODE BDF, orders 1-5: stiff problems
  arkode_erk,  // ARKODE ERKStep, explicit Runge-Kutta with the table OdeOptions::erk_table
  dop853,      // Dormand-Prince 8(5,3), 7th-order dense output (Hairer, Norsett, Wanner, II.10)
  verner7,     // Verner's most efficient 7(6) pair, 7th-order dense output (Verner 2010)
};

// Explicit Runge-Kutta tables of ARKODE (stages, embedded order, order). ARKODE's Verner 8-5-6 is
// left out: with SUNDIALS 6.4 its global error grew with time on the closed-form tests (a forced
// oscillator: 2.5e-8 at rtol 1e-13, more steps at rtol 1e-12 than at 1e-13).
enum class ErkTable {
  dormand_prince_7_4_5,
  fehlberg_13_7_8,
};

enum class OdeNonlinearSolver {
  newton,       // Newton with the dense direct linear solver: robust for any stiffness
  fixed_point,  // functional iteration: cheaper per step for non-stiff problems
};

// How the suite's Verner 7(6) gives the state at an output time inside a step
// (docs/performance.md measures them: at a given accuracy the pair's own is the cheapest on the
// feedback-only closed loop, the free one on the closed loop with a feedforward).
enum class OdeInterpolant {
  method,   // the pair's own 7th-order interpolant: 5 more evaluations of f on such a step
  free,     // of order 5 from the step's own stages and f at its end: no evaluations
  hermite,  // the quintic Hermite interpolant through y and f at the ends of this step and of the
            // step before: no evaluations (the first step of each segment uses the pair's own)
};

struct OdeOptions {
  double relative_tolerance = 1e-10;  // in (0, 1)
  double absolute_tolerance = 1e-12;  // > 0, so a component crossing zero keeps a finite weight
  OdeMethod method = OdeMethod::adams;
  long max_steps_between_outputs = 100000;                           // CVodeSetMaxNumSteps; > 0
  double max_step = 0.0;                                             // 0 = no limit
  OdeNonlinearSolver nonlinear_solver = OdeNonlinearSolver::newton;  // CVODE only
  // CVODE only; 0 keeps CVODE's default. max_order: 1-12 (Adams), 1-5 (BDF), default the maximum.
  int max_order = 0;
  long linear_solver_setup_frequency = 0;  // CVodeSetLSetupFrequency, steps; default 20
  long jacobian_evaluation_frequency = 0;  // CVodeSetJacEvalFrequency, steps; default 51
  ErkTable erk_table = ErkTable::dormand_prince_7_4_5;  // OdeMethod::arkode_erk only
  OdeInterpolant interpolant = OdeInterpolant::method;  // OdeMethod::verner7 only
};

// A short name of the method and its settings, e.g. "cvode-adams", "arkode-dormand-prince-7-4-5",
// "dop853".
std::string describe(const OdeOptions& options);

// Summed over every restart at a breakpoint (CVODE resets its counters on CVodeReInit). The
// explicit methods have no linear solver, Jacobian or nonlinear iteration: those stay 0.
struct OdeStatistics {
  long steps = 0;            // accepted steps
  long rhs_evaluations = 0;  // every call of f: difference-quotient Jacobians, dense output too
  long linear_solver_setups = 0;
  long jacobian_evaluations = 0;
  long error_test_failures = 0;
  long nonlinear_iterations = 0;
  long nonlinear_convergence_failures = 0;
  long restarts = 0;  // CVodeReInit calls, one per breakpoint crossed
  // dop853 and verner7: steps retried shorter because f was undefined at one of their stages
  // (integrate_ode below).
  long domain_rejections = 0;
};

// dy/dt = f(t, y). Must write all of dydt (unwritten entries are detected as non-finite).
// May throw: the exception is carried out of CVODE and rethrown unchanged by integrate_ode.
// A SimulationError of kind transform_infeasible says that f is undefined at (t, y); see
// integrate_ode for what the explicit methods do with it.
using OdeRightHandSide =
    std::function<void(double t, std::span<const double> y, std::span<double> dydt)>;

// Called at every output time with the state there; the span is only valid during the call.
// May throw to stop the run (e.g. divergence); the exception leaves integrate_ode unchanged.
using OdeObserver = std::function<void(double t, std::span<const double> y)>;

// Integrates dy/dt = f(t, y), y(t0) = y0, through the strictly increasing output_times
// (output_times[0] >= t0; if it equals t0 the observer sees y0). An empty observer is allowed.
//
// breakpoints (strictly increasing) are times where f is not smooth, e.g. a command whose second
// derivative jumps. No method steps across one: it stops there and restarts (CVODE:
// CVodeSetStopTime and CVodeReInit; ARKODE likewise; DOP853 ends a step on it and starts anew).
// Breakpoints outside (t0, output_times.back()) are ignored. If f itself jumps at a breakpoint tb,
// make f right-continuous (f(tb) = value after the jump, i.e. test `t >= tb`): the restart
// evaluates f at tb, and the steps before it see times below tb (a step ending exactly on tb calls
// f one ulp earlier; likewise at output_times.back()).
//
// Where f throws a SimulationError of kind transform_infeasible (f undefined there), DOP853 and
// verner7 take it for a step too long, whose stages left the domain of f: they retry the step 4
// times shorter and take no longer steps until the solution has passed the end of the first step
// that failed. They let the error out when 10 such retries happen before that, that is when the
// solution itself reaches the edge of the domain (then within 4^-9, about 4e-6, of that step of
// the edge). CVODE and ARKODE let it out at once.
//
// Throws InputError for bad arguments and SimulationError (with the time reached, the method's
// flag and the state) when the integration fails, including when f produces a non-finite value.
OdeStatistics integrate_ode(std::size_t dimension, const OdeRightHandSide& f, double t0,
                            std::span<const double> y0, std::span<const double> output_times,
                            std::span<const double> breakpoints, const OdeObserver& observer,
                            const OdeOptions& options = {});

}  // namespace ctol
