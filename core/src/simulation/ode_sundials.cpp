// The SUNDIALS drivers of integrate_ode: CVODE (Adams or BDF; dense Newton or fixed point) and
// ARKODE ERKStep (explicit Runge-Kutta). Both share the right-hand-side callback and the owners.
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <type_traits>

#include "ctol/foundation/errors.hpp"
#include "ode_integrator_internal.hpp"

namespace ctol::ode_internal {
namespace {

// ---- RAII owners --------------------------------------------------------------------------

struct ContextDeleter {
  void operator()(SUNContext context) const { SUNContext_Free(&context); }
};
using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;

struct VectorDeleter {
  void operator()(N_Vector vector) const { N_VDestroy(vector); }
};
using VectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

struct MatrixDeleter {
  void operator()(SUNMatrix matrix) const { SUNMatDestroy(matrix); }
};
using MatrixPtr = std::unique_ptr<std::remove_pointer_t<SUNMatrix>, MatrixDeleter>;

struct LinearSolverDeleter {
  void operator()(SUNLinearSolver solver) const { SUNLinSolFree(solver); }
};
struct NonlinearSolverDeleter {
  void operator()(SUNNonlinearSolver solver) const { SUNNonlinSolFree(solver); }
};
using NonlinearSolverPtr =
    std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinearSolverDeleter>;
using LinearSolverPtr =
    std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, LinearSolverDeleter>;

struct CvodeDeleter {
  void operator()(void* memory) const { CVodeFree(&memory); }
};
using CvodePtr = std::unique_ptr<void, CvodeDeleter>;

// CVodeGetReturnFlagName returns a malloc'ed string that the caller must free.
std::string flag_name(int flag, char* (*namer)(long int)) {
  const std::unique_ptr<char, decltype(&std::free)> name(namer(flag), &std::free);
  return name ? std::string(name.get()) : "flag " + std::to_string(flag);
}

// ---- state shared with the C callbacks ----------------------------------------------------

struct CallbackData {
  const OdeRightHandSide* f = nullptr;
  std::size_t dimension = 0;
  // The stop time ending the current segment (a breakpoint or the end) and the double below it.
  double segment_end = std::numeric_limits<double>::infinity();
  double before_segment_end = std::numeric_limits<double>::infinity();
  std::exception_ptr exception;
  NonFiniteValue non_finite;
  std::string cvode_message;  // last message from the solver's error handler
};

// CVODE and ARKODE are C: nothing may unwind through it, so every exception is caught and carried
// out.
int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) noexcept {
  auto& data = *static_cast<CallbackData*>(user_data);
  if (data.exception || data.non_finite.found) return -1;
  const std::size_t n = data.dimension;
  const std::span<const double> state(N_VGetArrayPointer(y), n);
  const std::span<double> dydt(N_VGetArrayPointer(ydot), n);
  if (!check_finite(state, true, t, data.non_finite)) return -1;
  // CVODE often ends the last step before a stop time exactly on it; if f jumps there, f(tb)
  // is the value after the jump and would spoil that step (repeated error-test failures).
  // One ulp earlier gives the left limit at no cost in accuracy.
  const double t_f = t >= data.segment_end ? data.before_segment_end : t;
  // NaN everywhere first, so an entry f forgot to write is caught by the check below.
  std::fill(dydt.begin(), dydt.end(), std::numeric_limits<double>::quiet_NaN());
  try {
    (*data.f)(t_f, state, dydt);
  } catch (...) {
    data.exception = std::current_exception();
    return -1;  // negative: unrecoverable, CVode returns at once
  }
  return check_finite(dydt, false, t, data.non_finite) ? 0 : -1;
}

// Replaces CVODE's default handler, which prints to stderr: the message goes into the
// SimulationError instead. Warnings (e.g. "t + h = t") are kept too, as context for a failure.
void error_handler(int /*error_code*/, const char* /*module*/, const char* function, char* message,
                   void* user_data) noexcept {
  try {
    auto& data = *static_cast<CallbackData*>(user_data);
    data.cvode_message = std::string(function ? function : "?") + ": " + (message ? message : "");
  } catch (...) {  // out of memory while reporting: drop the message rather than unwind
  }
}

[[noreturn]] void throw_setup_error(const char* call, int flag, const CallbackData& data) {
  std::ostringstream out;
  out << "CVODE setup: " << call << " failed (" << flag_name(flag, CVodeGetReturnFlagName) << ')';
  if (!data.cvode_message.empty()) out << ": " << data.cvode_message;
  throw SimulationError(out.str());
}

void check_setup(int flag, const char* call, const CallbackData& data) {
  if (flag != CV_SUCCESS) throw_setup_error(call, flag, data);
}

void check_linear_solver_setup(int flag, const char* call) {
  if (flag != CVLS_SUCCESS) {
    throw SimulationError(std::string("CVODE setup: ") + call + " failed (" +
                          flag_name(flag, CVodeGetLinReturnFlagName) + ")");
  }
}

void add_statistics(void* cvode, OdeStatistics& total) {
  long value = 0;
  // The getters only fail on a null memory pointer, which cannot happen here.
  CVodeGetNumSteps(cvode, &value);
  total.steps += value;
  CVodeGetNumRhsEvals(cvode, &value);
  total.rhs_evaluations += value;
  CVodeGetNumLinRhsEvals(cvode, &value);
  total.rhs_evaluations += value;
  CVodeGetNumLinSolvSetups(cvode, &value);
  total.linear_solver_setups += value;
  CVodeGetNumJacEvals(cvode, &value);
  total.jacobian_evaluations += value;
  CVodeGetNumErrTestFails(cvode, &value);
  total.error_test_failures += value;
  CVodeGetNumNonlinSolvIters(cvode, &value);
  total.nonlinear_iterations += value;
  CVodeGetNumNonlinSolvConvFails(cvode, &value);
  total.nonlinear_convergence_failures += value;
}

// Every SUNDIALS object of one run. Members are declared in creation order so they are destroyed
// in reverse: the CVODE memory first, the SUNContext last (everything else refers to it).
struct CvodeRun {
  CallbackData data;
  ContextPtr context;
  VectorPtr y;  // initial value (CVodeInit copies it), linear-solver template and output
  MatrixPtr matrix;
  LinearSolverPtr linear_solver;
  NonlinearSolverPtr fixed_point;  // before the CVODE memory so that it outlives it
  CvodePtr cvode;
};

// The context and the state vector, holding y0.
void create_vectors(const OdeProblem& p, CvodeRun& run) {
  SUNContext raw_context = nullptr;
  if (SUNContext_Create(nullptr, &raw_context) != 0 || raw_context == nullptr)
    throw SimulationError("CVODE setup: SUNContext_Create failed");
  run.context.reset(raw_context);
  run.y.reset(N_VNew_Serial(static_cast<sunindextype>(p.dimension), run.context.get()));
  if (!run.y) throw SimulationError("CVODE setup: N_VNew_Serial failed");
  // Fused vector kernels (inherited by CVODE's clones): one loop instead of up to 13
  // N_VLinearSum calls per interpolation at high Adams order; ~4% fewer instructions overall.
  if (N_VEnableFusedOps_Serial(run.y.get(), SUNTRUE) != 0)
    throw SimulationError("CVODE setup: N_VEnableFusedOps_Serial failed");
  std::copy(p.y0.begin(), p.y0.end(), N_VGetArrayPointer(run.y.get()));
}

// The CVODE memory with the tolerances, the nonlinear solver and the options.
void create_cvode(const OdeProblem& p, CvodeRun& run) {
  const OdeOptions& options = *p.options;
  const auto n = static_cast<sunindextype>(p.dimension);
  CallbackData& data = run.data;
  run.matrix.reset(SUNDenseMatrix(n, n, run.context.get()));
  if (!run.matrix) throw SimulationError("CVODE setup: SUNDenseMatrix failed");
  run.linear_solver.reset(SUNLinSol_Dense(run.y.get(), run.matrix.get(), run.context.get()));
  if (!run.linear_solver) throw SimulationError("CVODE setup: SUNLinSol_Dense failed");
  run.cvode.reset(
      CVodeCreate(options.method == OdeMethod::bdf ? CV_BDF : CV_ADAMS, run.context.get()));
  if (!run.cvode) throw SimulationError("CVODE setup: CVodeCreate failed");
  void* const mem = run.cvode.get();
  check_setup(CVodeSetErrHandlerFn(mem, error_handler, &data), "CVodeSetErrHandlerFn", data);
  check_setup(CVodeInit(mem, rhs_callback, p.t0, run.y.get()), "CVodeInit", data);
  check_setup(CVodeSetUserData(mem, &data), "CVodeSetUserData", data);
  check_setup(CVodeSStolerances(mem, options.relative_tolerance, options.absolute_tolerance),
              "CVodeSStolerances", data);
  if (options.nonlinear_solver == OdeNonlinearSolver::fixed_point) {
    // Non-stiff problems: no Jacobian, no linear solves; CVODE frees nothing it did not create.
    run.fixed_point.reset(SUNNonlinSol_FixedPoint(run.y.get(), 0, run.context.get()));
    if (!run.fixed_point) throw SimulationError("CVODE setup: SUNNonlinSol_FixedPoint failed");
    check_setup(CVodeSetNonlinearSolver(mem, run.fixed_point.get()), "CVodeSetNonlinearSolver",
                data);
  } else {
    check_linear_solver_setup(CVodeSetLinearSolver(mem, run.linear_solver.get(), run.matrix.get()),
                              "CVodeSetLinearSolver");
    if (options.linear_solver_setup_frequency > 0)
      check_linear_solver_setup(CVodeSetLSetupFrequency(mem, options.linear_solver_setup_frequency),
                                "CVodeSetLSetupFrequency");
    if (options.jacobian_evaluation_frequency > 0)
      check_linear_solver_setup(
          CVodeSetJacEvalFrequency(mem, options.jacobian_evaluation_frequency),
          "CVodeSetJacEvalFrequency");
  }
  check_setup(CVodeSetMaxNumSteps(mem, options.max_steps_between_outputs), "CVodeSetMaxNumSteps",
              data);
  if (options.max_step > 0.0)
    check_setup(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep", data);
  if (options.max_order > 0)
    check_setup(CVodeSetMaxOrd(mem, options.max_order), "CVodeSetMaxOrd", data);
}

// Stops CVODE at `stop` (a breakpoint or the end); f sees times below it as documented.
void set_stop_time(CvodeRun& run, double stop) {
  check_setup(CVodeSetStopTime(run.cvode.get(), stop), "CVodeSetStopTime", run.data);
  run.data.segment_end = stop;
  run.data.before_segment_end = std::nextafter(stop, -std::numeric_limits<double>::infinity());
}

// Integrates through every output time, restarting at each stop before the end. The loop CVODE
// and ARKODE's ERKStep share; `Stepper` holds the solver's calls: name, success, evolve(t_out,
// t), restart(t), set_stop(stop), add_statistics(total), flag_name(flag).
template <class Stepper>
OdeStatistics integrate_segments(const OdeProblem& p, Stepper stepper, CallbackData& data,
                                 N_Vector y) {
  const std::span<const double> state(N_VGetArrayPointer(y), p.dimension);
  const double tiny = time_tolerance(p);
  const std::vector<double> stops = segment_stops(p, tiny);
  std::size_t segment = 0;
  stepper.set_stop(stops[segment]);
  double t = p.t0;
  OdeStatistics statistics;
  for (const double t_out : p.output_times) {
    while (t_out - t > tiny) {
      const int flag = stepper.evolve(t_out, &t);
      if (data.exception) std::rethrow_exception(data.exception);
      if (flag < 0) {
        // ARKODE returns the time of the failed attempt (t_n + c_i h of the failing stage),
        // CVODE that of the last step; the state is that of the last step for both.
        throw_integration_error(Stepper::name, t, stepper.flag_name(flag), data.non_finite,
                                data.cvode_message, state);
      }
      if (segment + 1 < stops.size() && t >= stops[segment] - tiny) {
        // At a breakpoint: restart so that no step or interpolant spans it.
        stepper.add_statistics(statistics);
        stepper.restart(t);
        ++statistics.restarts;
        stepper.set_stop(stops[++segment]);
      }
      if (flag == Stepper::success) break;  // t == t_out
    }
    if (*p.observer) (*p.observer)(t_out, state);
  }
  stepper.add_statistics(statistics);
  return statistics;
}

// CVODE's calls for integrate_segments.
struct CvodeStepper {
  static constexpr const char* name = "CVODE";
  static constexpr int success = CV_SUCCESS;
  CvodeRun* run;
  int evolve(double t_out, double* t) const {
    return CVode(run->cvode.get(), t_out, run->y.get(), t, CV_NORMAL);
  }
  void restart(double t) const {
    check_setup(CVodeReInit(run->cvode.get(), t, run->y.get()), "CVodeReInit", run->data);
  }
  void set_stop(double stop) const { set_stop_time(*run, stop); }
  void add_statistics(OdeStatistics& total) const {
    ode_internal::add_statistics(run->cvode.get(), total);
  }
  std::string flag_name(int flag) const {
    return ode_internal::flag_name(flag, CVodeGetReturnFlagName);
  }
};

// ---- ARKODE ERKStep -------------------------------------------------------------------------

struct ErkStepDeleter {
  void operator()(void* memory) const { ERKStepFree(&memory); }
};
using ErkStepPtr = std::unique_ptr<void, ErkStepDeleter>;

struct ArkodeRun {
  CallbackData data;
  ContextPtr context;
  VectorPtr y;
  ErkStepPtr erk;
};

ARKODE_ERKTableID erk_table_id(ErkTable table) {
  return table == ErkTable::fehlberg_13_7_8 ? ARKODE_FEHLBERG_13_7_8 : ARKODE_DORMAND_PRINCE_7_4_5;
}

void check_arkode(int flag, const char* call, const CallbackData& data) {
  if (flag == ARK_SUCCESS) return;
  std::string message = std::string("ARKODE setup: ") + call + " failed (" +
                        flag_name(flag, ERKStepGetReturnFlagName) + ")";
  if (!data.cvode_message.empty()) message += ": " + data.cvode_message;
  throw SimulationError(message);
}

void create_erkstep(const OdeProblem& p, ArkodeRun& run) {
  const OdeOptions& options = *p.options;
  CallbackData& data = run.data;
  SUNContext raw_context = nullptr;
  if (SUNContext_Create(nullptr, &raw_context) != 0 || raw_context == nullptr)
    throw SimulationError("ARKODE setup: SUNContext_Create failed");
  run.context.reset(raw_context);
  run.y.reset(N_VNew_Serial(static_cast<sunindextype>(p.dimension), run.context.get()));
  if (!run.y) throw SimulationError("ARKODE setup: N_VNew_Serial failed");
  if (N_VEnableFusedOps_Serial(run.y.get(), SUNTRUE) != 0)
    throw SimulationError("ARKODE setup: N_VEnableFusedOps_Serial failed");
  std::copy(p.y0.begin(), p.y0.end(), N_VGetArrayPointer(run.y.get()));
  run.erk.reset(ERKStepCreate(rhs_callback, p.t0, run.y.get(), run.context.get()));
  if (!run.erk) throw SimulationError("ARKODE setup: ERKStepCreate failed");
  void* const mem = run.erk.get();
  check_arkode(ERKStepSetErrHandlerFn(mem, error_handler, &data), "ERKStepSetErrHandlerFn", data);
  check_arkode(ERKStepSetUserData(mem, &data), "ERKStepSetUserData", data);
  check_arkode(ERKStepSStolerances(mem, options.relative_tolerance, options.absolute_tolerance),
               "ERKStepSStolerances", data);
  check_arkode(ERKStepSetTableNum(mem, erk_table_id(options.erk_table)), "ERKStepSetTableNum",
               data);
  check_arkode(ERKStepSetMaxNumSteps(mem, options.max_steps_between_outputs),
               "ERKStepSetMaxNumSteps", data);
  if (options.max_step > 0.0)
    check_arkode(ERKStepSetMaxStep(mem, options.max_step), "ERKStepSetMaxStep", data);
  // Outputs between steps come from ARKODE's Hermite interpolant, at most of degree 5: below the
  // order of the 8th-order tables, so it sets the accuracy at tight tolerances
  // (docs/performance.md).
  check_arkode(ERKStepSetInterpolantDegree(mem, ARK_INTERP_MAX_DEGREE),
               "ERKStepSetInterpolantDegree", data);
}

void set_erk_stop_time(ArkodeRun& run, double stop) {
  check_arkode(ERKStepSetStopTime(run.erk.get(), stop), "ERKStepSetStopTime", run.data);
  run.data.segment_end = stop;
  run.data.before_segment_end = std::nextafter(stop, -std::numeric_limits<double>::infinity());
}

void add_erk_statistics(void* erk, OdeStatistics& total) {
  long value = 0;
  ERKStepGetNumSteps(erk, &value);
  total.steps += value;
  ERKStepGetNumRhsEvals(erk, &value);
  total.rhs_evaluations += value;
  ERKStepGetNumErrTestFails(erk, &value);
  total.error_test_failures += value;
}

// ARKODE ERKStep's calls for integrate_segments.
struct ErkStepper {
  static constexpr const char* name = "ARKODE";
  static constexpr int success = ARK_SUCCESS;
  ArkodeRun* run;
  int evolve(double t_out, double* t) const {
    return ERKStepEvolve(run->erk.get(), t_out, run->y.get(), t, ARK_NORMAL);
  }
  void restart(double t) const {
    check_arkode(ERKStepReInit(run->erk.get(), rhs_callback, t, run->y.get()), "ERKStepReInit",
                 run->data);
  }
  void set_stop(double stop) const { set_erk_stop_time(*run, stop); }
  void add_statistics(OdeStatistics& total) const { add_erk_statistics(run->erk.get(), total); }
  std::string flag_name(int flag) const {
    return ode_internal::flag_name(flag, ERKStepGetReturnFlagName);
  }
};

}  // namespace

OdeStatistics integrate_arkode_erk(const OdeProblem& problem) {
  ArkodeRun run;
  run.data.f = problem.f;
  run.data.dimension = problem.dimension;
  create_erkstep(problem, run);
  return integrate_segments(problem, ErkStepper{&run}, run.data, run.y.get());
}

OdeStatistics integrate_cvode(const OdeProblem& problem) {
  CvodeRun run;
  run.data.f = problem.f;
  run.data.dimension = problem.dimension;
  create_vectors(problem, run);
  create_cvode(problem, run);
  return integrate_segments(problem, CvodeStepper{&run}, run.data, run.y.get());
}

}  // namespace ctol::ode_internal
