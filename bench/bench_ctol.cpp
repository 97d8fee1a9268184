// Google Benchmark programs for the suite's algorithms (`make bench`, README: Performance).
// Every benchmark computes what it times and keeps the result alive; set-up is outside the loop.
#include <benchmark/benchmark.h>

#include "ctol/collocation_inversion.hpp"
#include "ctol/simulation.hpp"
#include "ctol/stable_inversion.hpp"
#include "ctol/tracking_controller.hpp"

namespace {

using namespace ctol;

const ScaledModel& model() {
  static const ScaledModel m = scale(dc8_default());
  return m;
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
  state.counters["cvode_steps"] = static_cast<double>(r.statistics.steps);
  state.counters["rhs_evaluations"] = static_cast<double>(r.statistics.rhs_evaluations);
  state.counters["outputs"] = static_cast<double>(r.samples.size());
}

// Fig 2: speed step 100 -> 130 m/s, NOE, printed gains, horizon state.range(0) s.
void run_feedback_only(benchmark::State& state, double duration, double output_step,
                       OdeNonlinearSolver solver = OdeNonlinearSolver::newton) {
  const auto command = std::make_shared<const NoeManeuver>(
      NoeParameters{.speed_mps = 130.0, .speed_before_mps = 100.0});
  const TrimPoint start = trim_level_flight(model(), 100.0);
  const auto reference =
      std::make_shared<const ConstantPitchReference>(trim_level_flight(model(), 130.0).theta);
  const TrackingController controller(model(), command, printed_gains_feedback_only(), reference);
  const Plant plant(dc8_default());
  SimulationOptions options;
  options.duration_s = duration;
  options.output_step_s = output_step;
  options.ode.nonlinear_solver = solver;
  SimulationResult last;
  for (auto _ : state) {
    last = simulate_closed_loop(plant, controller, start.state, options);
    benchmark::DoNotOptimize(last.samples.data());
  }
  report(state, last);
}

void BM_FeedbackOnlyRun120s(benchmark::State& state) {
  run_feedback_only(state, 120.0, 0.01);
}
BENCHMARK(BM_FeedbackOnlyRun120s)->Unit(benchmark::kMillisecond);

void BM_FeedbackOnlyRun120sFixedPoint(benchmark::State& state) {
  run_feedback_only(state, 120.0, 0.01, OdeNonlinearSolver::fixed_point);
}
BENCHMARK(BM_FeedbackOnlyRun120sFixedPoint)->Unit(benchmark::kMillisecond);

void BM_FeedforwardRun120s(benchmark::State& state) {
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model(), command, 130.0);
  const auto feedforward = std::make_shared<const BoundedPitchReference>(invert_picard(dynamics));
  const TrackingController controller(model(), command, printed_gains_with_feedforward(),
                                      feedforward);
  const Plant plant(dc8_default());
  State start;
  start << 0.0, 130.0 / model().g, 0.0, 0.0, 0.0227, 0.0;
  SimulationResult last;
  for (auto _ : state) {
    last = simulate_closed_loop(plant, controller, start);
    benchmark::DoNotOptimize(last.samples.data());
  }
  report(state, last);
}
BENCHMARK(BM_FeedforwardRun120s)->Unit(benchmark::kMillisecond);

// Cost against the horizon (output every 0.01 s) ...
void BM_FeedbackOnlyHorizon(benchmark::State& state) {
  run_feedback_only(state, static_cast<double>(state.range(0)), 0.01);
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
  run_feedback_only(state, 120.0, 120.0 / static_cast<double>(state.range(0)));
  state.SetComplexityN(state.range(0));
}
BENCHMARK(BM_FeedbackOnlyOutputs)
    ->Arg(120)
    ->Arg(1200)
    ->Arg(12000)
    ->Arg(120000)
    ->Unit(benchmark::kMillisecond)
    ->Complexity(benchmark::oN);

}  // namespace

BENCHMARK_MAIN();
