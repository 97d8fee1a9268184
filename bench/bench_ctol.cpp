// Google Benchmark programs for the suite's algorithms (`make bench`, docs/performance.md).
// Every benchmark computes what it times and keeps the result alive; set-up is outside the loop.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

#include "closed_loop_cases.hpp"
#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/simulation/simulation.hpp"
#include "ctol/sweep/study_integrator.hpp"

namespace {

using namespace ctol;

const ScaledModel& model() {
  return bench::dc8_model();
}

// A state in manoeuvre: climbing, pitched up, pitching.
State manoeuvre_state() {
  State s;
  s << 120.0, 130.0 / 9.80665, 4.0, 0.45, 0.06, 0.01;
  return s;
}

void BM_ControlTransform(benchmark::State& state) {
  const State s = manoeuvre_state();
  Demand d{0.01, 0.03};
  for (auto _ : state) {
    benchmark::DoNotOptimize(d);
    Controls u = transform_controls(model(), s, d);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_ControlTransform);

void BM_DynamicsRightHandSide(benchmark::State& state) {
  const State s = manoeuvre_state();
  Controls u{0.11, 0.02};
  for (auto _ : state) {
    benchmark::DoNotOptimize(u);
    State d = state_derivative(model(), s, u);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_DynamicsRightHandSide);

void BM_CareLqr4x4(benchmark::State& state) {
  const NominalSystem nominal = nominal_system(model(), 130.0);
  for (auto _ : state) {
    LqrDesign design = design_pitch_loop(nominal);
    benchmark::DoNotOptimize(design.K.data());
  }
}
BENCHMARK(BM_CareLqr4x4);

void BM_NominalSystem(benchmark::State& state) {
  for (auto _ : state) {
    NominalSystem nominal = nominal_system(model(), 130.0);
    benchmark::DoNotOptimize(nominal.A.data());
  }
}
BENCHMARK(BM_NominalSystem);

void BM_PicardOneIteration(benchmark::State& state) {
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model(), command, 130.0);
  InversionOptions options;
  options.tolerance_rad = 1.0;  // the first update (0.05 rad) is below it: one iteration
  options.compute_residual = false;
  for (auto _ : state) {
    BoundedSolution s = invert_picard(dynamics, options);
    benchmark::DoNotOptimize(s.theta.data());
  }
}
BENCHMARK(BM_PicardOneIteration)->Unit(benchmark::kMillisecond);

void BM_StableInversionNoe(benchmark::State& state) {
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model(), command, 130.0);
  InversionOptions options;  // 1e-10 rad, step 0.01 s
  options.compute_residual = false;
  BoundedSolution last;
  for (auto _ : state) {
    last = invert_picard(dynamics, options);
    benchmark::DoNotOptimize(last.theta.data());
  }
  state.counters["iterations"] = static_cast<double>(last.history.size());
  state.counters["final_update_rad"] = last.history.back().update_rad;
  state.counters["grid_points"] = static_cast<double>(last.grid.t.size());
}
BENCHMARK(BM_StableInversionNoe)->Unit(benchmark::kMillisecond);

void BM_CollocationInversionNoe(benchmark::State& state) {
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model(), command, 130.0);
  BoundedSolution last;
  for (auto _ : state) {
    last = invert_collocation(dynamics);
    benchmark::DoNotOptimize(last.theta.data());
  }
  state.counters["iterations"] = static_cast<double>(last.history.size());
  state.counters["final_update_rad"] = last.history.back().update_rad;
}
BENCHMARK(BM_CollocationInversionNoe)->Unit(benchmark::kMillisecond);

void report(benchmark::State& state, const SimulationResult& r) {
  state.counters["steps"] = static_cast<double>(r.statistics.steps);
  state.counters["rhs_evaluations"] = static_cast<double>(r.statistics.rhs_evaluations);
  state.counters["outputs"] = static_cast<double>(r.samples.size());
}

const bench::ClosedLoopRun& feedback_only_case() {
  static const bench::ClosedLoopRun run(bench::ClosedLoopCase::feedback_only);
  return run;
}

const bench::ClosedLoopRun& feedforward_case() {
  static const bench::ClosedLoopRun run(bench::ClosedLoopCase::feedforward);
  return run;
}

void run_case(benchmark::State& state, const bench::ClosedLoopRun& run, const OdeOptions& ode,
              double duration = 120.0, double output_step = 0.01) {
  SimulationResult last;
  for (auto _ : state) {
    last = run.run(ode, duration, output_step);
    benchmark::DoNotOptimize(last.samples.data());
  }
  report(state, last);
  state.SetLabel(describe(ode));
}

OdeOptions ode(OdeMethod method, double rtol, int max_order = 0, long setup_frequency = 0,
               ErkTable table = ErkTable::dormand_prince_7_4_5) {
  OdeOptions o;
  o.method = method;
  o.relative_tolerance = rtol;
  o.max_order = max_order;
  o.linear_solver_setup_frequency = setup_frequency;
  o.erk_table = table;
  return o;
}

// DOP853 and Verner 7(6) at least as accurate as the figures' setting (CVODE Adams, rtol 1e-10)
// on both cases: dop853_equal_accuracy_rtol and verner7_equal_accuracy_rtol of
// ctol/sweep/study_integrator.hpp, points of the work-precision grid.

// Fig 2: speed step 100 -> 130 m/s, NOE, printed gains. The figures' setting first ...
void BM_FeedbackOnlyRun120s(benchmark::State& state) {
  run_case(state, feedback_only_case(), OdeOptions{});
}
BENCHMARK(BM_FeedbackOnlyRun120s)->Unit(benchmark::kMillisecond);

// ... then the integrator variants (docs/performance.md compares them by the ratio of medians).
void BM_FeedbackOnlyRun120sMethod(benchmark::State& state, OdeOptions options) {
  run_case(state, feedback_only_case(), options);
}
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, adams_maxord6_lsetup50,
                  ode(OdeMethod::adams, 1e-10, 6, 50))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, adams_lsetup50, ode(OdeMethod::adams, 1e-10, 0, 50))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, adams_maxord6, ode(OdeMethod::adams, 1e-10, 6))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, bdf, ode(OdeMethod::bdf, 1e-10))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, arkode_dormand_prince,
                  ode(OdeMethod::arkode_erk, 1e-10))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, arkode_fehlberg,
                  ode(OdeMethod::arkode_erk, 1e-10, 0, 0, ErkTable::fehlberg_13_7_8))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, dop853_same_rtol, ode(OdeMethod::dop853, 1e-10))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, dop853_equal_accuracy,
                  ode(OdeMethod::dop853, dop853_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyRun120sMethod, verner7_equal_accuracy,
                  ode(OdeMethod::verner7, verner7_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);

// The work of the SciPy peer's run (bench/peer/peer.py): the states on the output grid and the
// total error there, nothing else recorded (SampleRecord::state).
void run_trajectory(benchmark::State& state, const bench::ClosedLoopRun& run,
                    const OdeOptions& ode) {
  SimulationResult last;
  std::vector<double> error;
  for (auto _ : state) {
    last = run.run(ode, 120.0, 0.01, SampleRecord::state);
    error = bench::total_error(last);
    benchmark::DoNotOptimize(error.data());
  }
  report(state, last);
  state.SetLabel(describe(ode));
}

void BM_FeedbackOnlyTrajectory120s(benchmark::State& state, OdeOptions options) {
  run_trajectory(state, feedback_only_case(), options);
}
BENCHMARK_CAPTURE(BM_FeedbackOnlyTrajectory120s, figures_setting, OdeOptions{})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedbackOnlyTrajectory120s, verner7_equal_accuracy,
                  ode(OdeMethod::verner7, verner7_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);

void BM_FeedforwardTrajectory120s(benchmark::State& state, OdeOptions options) {
  run_trajectory(state, feedforward_case(), options);
}
BENCHMARK_CAPTURE(BM_FeedforwardTrajectory120s, figures_setting, OdeOptions{})
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedforwardTrajectory120s, verner7_equal_accuracy,
                  ode(OdeMethod::verner7, verner7_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedforwardTrajectory120s, verner7_free_equal_accuracy,
                  [] {
                    OdeOptions o =
                        ode(OdeMethod::verner7, verner7_free_feedforward_equal_accuracy_rtol);
                    o.interpolant = OdeInterpolant::free;
                    return o;
                  }())
    ->Unit(benchmark::kMillisecond);

void BM_FeedbackOnlyRun120sFixedPoint(benchmark::State& state) {
  OdeOptions options;
  options.nonlinear_solver = OdeNonlinearSolver::fixed_point;
  run_case(state, feedback_only_case(), options);
}
BENCHMARK(BM_FeedbackOnlyRun120sFixedPoint)->Unit(benchmark::kMillisecond);

// Fig 6: feedforward + feedback from the paper's initial state.
void BM_FeedforwardRun120s(benchmark::State& state) {
  run_case(state, feedforward_case(), OdeOptions{});
}
BENCHMARK(BM_FeedforwardRun120s)->Unit(benchmark::kMillisecond);

void BM_FeedforwardRun120sMethod(benchmark::State& state, OdeOptions options) {
  run_case(state, feedforward_case(), options);
}
BENCHMARK_CAPTURE(BM_FeedforwardRun120sMethod, bdf, ode(OdeMethod::bdf, 1e-10))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedforwardRun120sMethod, dop853_equal_accuracy,
                  ode(OdeMethod::dop853, dop853_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_FeedforwardRun120sMethod, verner7_equal_accuracy,
                  ode(OdeMethod::verner7, verner7_equal_accuracy_rtol))
    ->Unit(benchmark::kMillisecond);

// Cost against the horizon (output every 0.01 s) ...
void BM_FeedbackOnlyHorizon(benchmark::State& state) {
  run_case(state, feedback_only_case(), OdeOptions{}, static_cast<double>(state.range(0)), 0.01);
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_FeedbackOnlyHorizon)
    ->Arg(15)
    ->Arg(30)
    ->Arg(60)
    ->Arg(120)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

// ... and against the number of outputs over the 120 s run (outputs = 120 / step).
void BM_FeedbackOnlyOutputs(benchmark::State& state) {
  run_case(state, feedback_only_case(), OdeOptions{}, 120.0,
           120.0 / static_cast<double>(state.range(0)));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_FeedbackOnlyOutputs)
    ->Arg(120)
    ->Arg(1200)
    ->Arg(12000)
    ->Arg(120000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

// Throughput: NOE runs with their inversions per second, on one core and on every core (threads
// 0: std::thread::hardware_concurrency(); `make bench` runs that case unpinned). A run is a
// design (the stable inversion along its command), a flight and its verdict.
void BM_NoeBatch(benchmark::State& state, unsigned threads) {
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  const std::vector<bench::NoeBatchCase> batch = bench::noe_batch(35);
  std::size_t passed = 0;
  for (auto _ : state) {
    passed = bench::fly_noe_batch(batch, threads);
    benchmark::DoNotOptimize(passed);
  }
  if (passed != batch.size()) state.SkipWithError("a run of the batch did not pass");
  const double runs = static_cast<double>(batch.size() * state.iterations());
  state.counters["threads"] = threads;
  state.counters["runs_per_s"] = benchmark::Counter(runs, benchmark::Counter::kIsRate);
  state.counters["runs_per_s_per_core"] =
      benchmark::Counter(runs / threads, benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_NoeBatch, one_core, 1u)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_NoeBatch, all_cores, 0u)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
