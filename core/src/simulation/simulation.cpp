#include "ctol/simulation/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

State as_state(std::span<const double> y) {
  return Eigen::Map<const State>(y.data());
}

std::string describe_state(const State& s) {
  return fmt::format("(x, x', z, z', theta, theta') = ({:.6g})",
                     fmt::join(s.data(), s.data() + 6, ", "));
}

// The combined state of a run: [aircraft (6) | actuators | controller].
struct StateLayout {
  std::size_t actuators = 0;
  std::size_t controller = 0;
  std::size_t size() const { return 6 + actuators + controller; }
  std::span<const double> actuator_part(std::span<const double> y) const {
    return y.subspan(6, actuators);
  }
  std::span<double> actuator_part(std::span<double> y) const { return y.subspan(6, actuators); }
  std::span<const double> controller_part(std::span<const double> y) const {
    return y.subspan(6 + actuators, controller);
  }
  std::span<double> controller_part(std::span<double> y) const {
    return y.subspan(6 + actuators, controller);
  }
};

[[noreturn]] void throw_transform_failure(double t, const TransformError& e) {
  throw SimulationError(fmt::format("at t = {:.6f} s: {}", t, e.what()),
                        SimulationFailure::transform_infeasible, t);
}

// The aircraft's state and flight path, computed once per evaluation for the controller and
// the plant's equations alike.
Measurement measure_at(double t, std::span<const double> y) {
  try {
    return measure(as_state(y));
  } catch (const TransformError& e) {
    throw_transform_failure(t, e);
  }
}

// The state with the flight path relative to the air (plants in turbulence).
Measurement air_relative_at(const Plant& plant, double t, const Measurement& inertial) {
  try {
    return plant.air_relative(t, inertial);
  } catch (const TransformError& e) {
    throw_transform_failure(t, e);
  }
}

// The controller at t; a transform failure becomes a SimulationError that says when.
ControllerOutput evaluate_controller(const Controller& controller, const StateLayout& layout,
                                     double t, const Measurement& plant,
                                     const CommandPoint& command, std::span<const double> y,
                                     std::span<double> dydt) {
  try {
    return controller.evaluate(t, plant, command, layout.controller_part(y),
                               layout.controller_part(dydt));
  } catch (const TransformError& e) {
    throw_transform_failure(t, e);
  }
}

std::vector<double> output_times_of(const SimulationOptions& options) {
  const auto count =
      static_cast<std::size_t>(std::llround(options.duration_s / options.output_step_s));
  std::vector<double> times(count + 1);
  for (std::size_t i = 0; i <= count; ++i) {
    times[i] = options.start_s + static_cast<double>(i) * options.output_step_s;
  }
  return times;
}

void check_inputs(const State& initial_state, const SimulationOptions& options) {
  if (!(options.duration_s > 0.0) || !(options.output_step_s > 0.0)) {
    throw InputError(fmt::format("simulation: duration {} s and output step {} s must be positive",
                                 options.duration_s, options.output_step_s));
  }
  // Size limit, before anything is allocated: 2e6 output samples (about 200 MB per 1e6, measured).
  if (!(options.duration_s / options.output_step_s <= 2e6)) {
    throw InputError(fmt::format(
        "simulation: {:g} s at output step {:g} s is {:.3g} samples, more than the limit 2e6",
        options.duration_s, options.output_step_s, options.duration_s / options.output_step_s));
  }
  if (!initial_state.allFinite()) {
    throw InputError("simulation: initial state is not finite: " + describe_state(initial_state));
  }
}

// Initial value of the combined state: the aircraft's, then the actuators where the commanded
// controls at t0 put them, then the controller's own.
std::vector<double> initial_value(const Plant& plant, const Controller& controller,
                                  const StateLayout& layout, const State& initial_state,
                                  double t0) {
  std::vector<double> y(layout.size());
  std::copy(initial_state.data(), initial_state.data() + 6, y.begin());
  const std::vector<double> own = controller.initial_state(t0, initial_state);
  if (own.size() != layout.controller) {
    throw InputError(fmt::format("simulation: controller '{}' gave {} initial states for {}",
                                 controller.name(), own.size(), layout.controller));
  }
  std::copy(own.begin(), own.end(), y.begin() + static_cast<long>(6 + layout.actuators));
  if (layout.actuators > 0) {
    std::vector<double> scratch(layout.size());
    const Measurement start = measure_at(t0, y);
    const Controls commanded =
        evaluate_controller(controller, layout, t0, start, controller.command().at(t0), y, scratch)
            .controls;
    const std::vector<double> actuators = plant.initial_actuator_state(start, commanded);
    std::copy(actuators.begin(), actuators.end(), y.begin() + 6);
  }
  return y;
}

// One output sample into `sample` (reused from one output to the next), with the divergence
// checks of the run.
void fill_sample(const Plant& plant, const Controller& controller, const StateLayout& layout,
                 const SimulationOptions& options, double t, std::span<const double> y,
                 std::span<double> scratch, TrajectorySample& sample, bool& within_limits) {
  sample.t = t;
  sample.state = as_state(y);
  sample.command = controller.command().at(t);
  if (options.record == SampleRecord::full) {
    const Measurement measured = measure_at(t, y);
    const ControllerOutput out =
        evaluate_controller(controller, layout, t, measured, sample.command, y, scratch);
    sample.commanded = out.controls;
    sample.demand = out.demand;
    // The elevator acts in the air the aircraft flies through.
    const Measurement acting = plant.gusts() ? air_relative_at(plant, t, measured) : measured;
    if (options.watch_limits && within_limits) {
      within_limits = plant.within_limits(acting, out.controls);
    }
    sample.controls = plant.applied_controls(acting, out.controls, layout.actuator_part(y),
                                             layout.actuator_part(scratch));
    sample.elevator_rad = plant.elevator_deflection(acting, sample.controls);
    sample.elevator_commanded_rad = plant.actuators().mode == ActuatorMode::ideal
                                        ? sample.elevator_rad
                                        : plant.elevator_deflection(acting, sample.commanded);
    if (controller.has_pitch_reference()) {
      sample.pitch_reference_rad = std::isnan(out.pitch_reference_rad)
                                       ? controller.pitch_reference(t)
                                       : out.pitch_reference_rad;
    }
  } else {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    sample.controls = sample.commanded = Controls{nan, nan};
    sample.demand = Demand{nan, nan};
  }
  const std::span<const double> own = layout.controller_part(y);
  sample.controller_state.assign(own.begin(), own.end());

  const double g = plant.model().g;
  const double total = total_error_m(sample, g);
  const double pitch = sample.state[state_index::theta];
  if (std::abs(pitch) > options.max_abs_pitch_rad) {
    throw SimulationError(
        fmt::format("diverged at t = {:.3f} s: |pitch| {:.4g} rad > {} rad; state {}", t,
                    std::abs(pitch), options.max_abs_pitch_rad, describe_state(sample.state)),
        SimulationFailure::diverged, t);
  }
  if (total > options.max_tracking_error_m) {
    throw SimulationError(
        fmt::format("diverged at t = {:.3f} s: tracking error {:.4g} m > {} m; state {}", t, total,
                    options.max_tracking_error_m, describe_state(sample.state)),
        SimulationFailure::diverged, t);
  }
}

using SampleSink = std::function<void(const TrajectorySample&)>;

struct ClosedLoopOutcome {
  OdeStatistics statistics;
  std::optional<SimulationFailureReport> failure;
  std::optional<bool> within_limits;
};

// Integrates the closed loop through `output_times` (output_times_of the options, which
// check_inputs has accepted) and hands every output sample to `keep`, in time order. A failure
// mid-run with options.stop_at_failure comes back as the report, at the time it names or else
// at the last sample's.
ClosedLoopOutcome run_closed_loop(const Plant& plant, const Controller& controller,
                                  const State& initial_state, const SimulationOptions& options,
                                  const std::vector<double>& output_times, const SampleSink& keep) {
  const StateLayout layout{plant.actuator_state_size(), controller.state_size()};
  const std::vector<double> y0 =
      initial_value(plant, controller, layout, initial_state, options.start_s);

  bool within_limits = true;
  auto right_hand_side = [&](double t, std::span<const double> y, std::span<double> dydt) {
    const Measurement measured = measure_at(t, y);
    const ControllerOutput out =
        evaluate_controller(controller, layout, t, measured, controller.command().at(t), y, dydt);
    if (plant.gusts()) {  // the controller measures the inertial state, the forces see the air
      const Measurement air = air_relative_at(plant, t, measured);
      if (options.watch_limits && within_limits) {
        within_limits = plant.within_limits(air, out.controls);
      }
      const Controls u = plant.applied_controls(air, out.controls, layout.actuator_part(y),
                                                layout.actuator_part(dydt));
      Eigen::Map<State>(dydt.data()) = plant.derivative(air, u);
      return;
    }
    if (options.watch_limits && within_limits) {
      within_limits = plant.within_limits(measured, out.controls);
    }
    const Controls u = plant.applied_controls(measured, out.controls, layout.actuator_part(y),
                                              layout.actuator_part(dydt));
    Eigen::Map<State>(dydt.data()) = plant.derivative(measured, u);
  };

  std::vector<double> scratch(layout.size());
  TrajectorySample sample;
  double reached = options.start_s;
  auto observer = [&](double t, std::span<const double> y) {
    fill_sample(plant, controller, layout, options, t, y, scratch, sample, within_limits);
    keep(sample);
    reached = t;
  };

  ClosedLoopOutcome outcome;
  try {
    outcome.statistics =
        integrate_ode(layout.size(), right_hand_side, options.start_s, y0, output_times,
                      controller.breakpoints(), observer, options.ode);
  } catch (const SimulationError& e) {
    if (!options.stop_at_failure) throw;
    outcome.failure = SimulationFailureReport{e.kind(), e.time_s().value_or(reached), e.what()};
  }
  if (options.watch_limits) outcome.within_limits = within_limits;
  return outcome;
}

// tracking_metrics, actuator_report and summarize as running sums: fed the samples in time
// order, it gives their numbers, operation for operation, with or without the samples kept.
class SummaryBuilder {
 public:
  SummaryBuilder(double g, double output_step_s, std::optional<ActuatorLimits> limits,
                 double fallback_pitch_rad)
      : g_(g), dt_(output_step_s), limits_(limits), fallback_pitch_rad_(fallback_pitch_rad) {
    actuators_.peak_thrust_to_weight = -std::numeric_limits<double>::infinity();
    actuators_.min_thrust_to_weight = std::numeric_limits<double>::infinity();
  }

  void add(const TrajectorySample& s) {
    add_tracking(s);
    if (limits_) add_actuators(s);
    previous_t_ = s.t;
    previous_elevator_rad_ = s.elevator_rad;
    previous_elevator_commanded_rad_ = s.elevator_commanded_rad;
    last_t_ = s.t;
    ++count_;
  }

  TrackingMetrics tracking() const {
    TrackingMetrics m = tracking_;
    if (count_ > 0) m.rms_total_error_m = std::sqrt(sum_of_squares_ / static_cast<double>(count_));
    return m;
  }

  // Of the limits given at construction.
  ActuatorReport actuators() const {
    if (count_ == 0) return ActuatorReport{};
    ActuatorReport a = actuators_;
    a.feasible = a.seconds_thrust_above_max == 0.0 && a.seconds_thrust_below_min == 0.0 &&
                 a.seconds_elevator_beyond_max == 0.0;
    a.feasible_with_rate_limit = a.feasible && a.seconds_elevator_rate_beyond_max == 0.0;
    return a;
  }

  RunSummary summary(std::optional<SimulationFailureReport> failure) const {
    RunSummary summary;
    summary.tracking = tracking();
    if (std::isnan(summary.tracking.max_pitch_deviation_rad)) {
      summary.tracking.max_pitch_deviation_rad = worst_from_fallback_rad_;
    }
    if (limits_) summary.actuators = actuators();
    summary.failure = std::move(failure);
    summary.simulated_s = count_ == 0 ? 0.0 : last_t_;
    return summary;
  }

 private:
  void add_tracking(const TrajectorySample& s) {
    TrackingMetrics& m = tracking_;
    const double ex = error_x_m(s, g_);
    const double ez = error_z_m(s, g_);
    const double total = std::sqrt(ex * ex + ez * ez);
    if (total > m.max_total_error_m) {
      m.max_total_error_m = total;
      m.time_of_max_total_error_s = s.t;
    }
    sum_of_squares_ += total * total;
    m.max_abs_ex_m = std::max(m.max_abs_ex_m, std::abs(ex));
    m.max_abs_ez_m = std::max(m.max_abs_ez_m, std::abs(ez));
    m.max_abs_ux = std::max(m.max_abs_ux, std::abs(s.controls.u_x));
    m.max_abs_um = std::max(m.max_abs_um, std::abs(s.controls.u_m));
    if (std::isfinite(s.pitch_reference_rad)) {
      const double deviation = std::abs(s.state[state_index::theta] - s.pitch_reference_rad);
      m.max_pitch_deviation_rad = std::isnan(m.max_pitch_deviation_rad)
                                      ? deviation
                                      : std::max(m.max_pitch_deviation_rad, deviation);
    }
    worst_from_fallback_rad_ = std::max(
        worst_from_fallback_rad_, std::abs(s.state[state_index::theta] - fallback_pitch_rad_));
  }

  void add_actuators(const TrajectorySample& s) {
    ActuatorReport& a = actuators_;
    const ActuatorLimits& limits = *limits_;
    a.peak_thrust_to_weight = std::max(a.peak_thrust_to_weight, s.controls.u_x);
    a.min_thrust_to_weight = std::min(a.min_thrust_to_weight, s.controls.u_x);
    // NaN (unknown elevator) propagates through max: the report says "not known".
    a.peak_elevator_rad = std::isnan(s.elevator_rad)
                              ? s.elevator_rad
                              : std::max(a.peak_elevator_rad, std::abs(s.elevator_rad));
    if (s.commanded.u_x > limits.thrust_to_weight_max) a.seconds_thrust_above_max += dt_;
    if (s.commanded.u_x < limits.thrust_to_weight_min) a.seconds_thrust_below_min += dt_;
    if (std::abs(s.elevator_commanded_rad) > limits.elevator_max_rad)
      a.seconds_elevator_beyond_max += dt_;
    if (count_ == 0) return;
    const double step = s.t - previous_t_;
    const double rate = std::abs(s.elevator_rad - previous_elevator_rad_) / step;
    a.peak_elevator_rate_radps =
        std::isnan(rate) ? rate : std::max(a.peak_elevator_rate_radps, rate);
    const double commanded_rate =
        std::abs(s.elevator_commanded_rad - previous_elevator_commanded_rad_) / step;
    if (limits.elevator_rate_max_radps > 0.0 && commanded_rate > limits.elevator_rate_max_radps)
      a.seconds_elevator_rate_beyond_max += dt_;
  }

  double g_;
  double dt_;
  std::optional<ActuatorLimits> limits_;
  double fallback_pitch_rad_;
  TrackingMetrics tracking_;
  double sum_of_squares_ = 0.0;
  double worst_from_fallback_rad_ = 0.0;
  ActuatorReport actuators_;
  std::size_t count_ = 0;
  double last_t_ = 0.0;
  double previous_t_ = 0.0;
  double previous_elevator_rad_ = 0.0;
  double previous_elevator_commanded_rad_ = 0.0;
};

SummaryBuilder summary_of(const SimulationResult& r, std::optional<ActuatorLimits> limits,
                          double fallback_pitch_rad) {
  SummaryBuilder builder(r.g, r.output_step_s, limits, fallback_pitch_rad);
  for (const TrajectorySample& s : r.samples) builder.add(s);
  return builder;
}

}  // namespace

std::vector<double> output_times(const SimulationOptions& options) {
  return output_times_of(options);
}

double error_x_m(const TrajectorySample& s, double g) {
  return s.state[state_index::x] * g - s.command.x;
}

double error_z_m(const TrajectorySample& s, double g) {
  return s.state[state_index::z] * g - s.command.z;
}

// sqrt, not hypot: tracking errors are far from overflow, and hypot costs several times more.
double total_error_m(const TrajectorySample& s, double g) {
  const double ex = error_x_m(s, g), ez = error_z_m(s, g);
  return std::sqrt(ex * ex + ez * ez);
}

SimulationResult simulate_closed_loop(const Plant& plant, const Controller& controller,
                                      const State& initial_state,
                                      const SimulationOptions& options) {
  SimulationResult result;
  result.g = plant.model().g;
  result.output_step_s = options.output_step_s;
  check_inputs(initial_state, options);
  const std::vector<double> times = output_times_of(options);
  result.samples.reserve(times.size());
  ClosedLoopOutcome outcome =
      run_closed_loop(plant, controller, initial_state, options, times,
                      [&](const TrajectorySample& s) { result.samples.push_back(s); });
  result.statistics = outcome.statistics;
  result.failure = std::move(outcome.failure);
  result.within_limits = outcome.within_limits;
  return result;
}

RunSummary simulate_summary(const Plant& plant, const Controller& controller,
                            const State& initial_state, const SimulationOptions& options,
                            double fallback_pitch_rad) {
  if (options.record != SampleRecord::full) {
    throw InputError("simulate_summary: the summary needs the full samples (record = full)");
  }
  SummaryBuilder builder(plant.model().g, options.output_step_s, plant.actuators().limits,
                         fallback_pitch_rad);
  check_inputs(initial_state, options);
  ClosedLoopOutcome outcome =
      run_closed_loop(plant, controller, initial_state, options, output_times_of(options),
                      [&](const TrajectorySample& s) { builder.add(s); });
  RunSummary summary = builder.summary(std::move(outcome.failure));
  summary.within_limits = outcome.within_limits;
  return summary;
}

TrackingMetrics tracking_metrics(const SimulationResult& r) {
  return summary_of(r, std::nullopt, 0.0).tracking();
}

nlohmann::json to_json(const TrackingMetrics& m) {
  return {{"max_total_error_m", m.max_total_error_m},
          {"rms_total_error_m", m.rms_total_error_m},
          {"max_abs_ex_m", m.max_abs_ex_m},
          {"max_abs_ez_m", m.max_abs_ez_m},
          {"time_of_max_total_error_s", m.time_of_max_total_error_s},
          {"max_abs_ux", m.max_abs_ux},
          {"max_abs_um_radps2", m.max_abs_um},
          {"max_pitch_deviation_rad", number_or_null(m.max_pitch_deviation_rad)}};
}

nlohmann::json to_json(const OdeStatistics& s) {
  return {{"steps", s.steps},
          {"rhs_evaluations", s.rhs_evaluations},
          {"linear_solver_setups", s.linear_solver_setups},
          {"jacobian_evaluations", s.jacobian_evaluations},
          {"error_test_failures", s.error_test_failures},
          {"nonlinear_iterations", s.nonlinear_iterations},
          {"restarts", s.restarts}};
}

nlohmann::json to_json(const SimulationFailureReport& f) {
  return {{"kind", to_string(f.kind)}, {"time_s", f.time_s}, {"message", f.message}};
}

ActuatorReport actuator_report(const SimulationResult& r, const ActuatorLimits& limits) {
  return summary_of(r, limits, 0.0).actuators();
}

nlohmann::json to_json(const ActuatorReport& a) {
  constexpr double degree = 3.14159265358979323846 / 180.0;
  return {{"peak_thrust_to_weight", a.peak_thrust_to_weight},
          {"min_thrust_to_weight", a.min_thrust_to_weight},
          {"peak_elevator_deg", number_or_null(a.peak_elevator_rad / degree)},
          {"peak_elevator_rate_degps", number_or_null(a.peak_elevator_rate_radps / degree)},
          {"seconds_thrust_above_max", a.seconds_thrust_above_max},
          {"seconds_thrust_below_min", a.seconds_thrust_below_min},
          {"seconds_elevator_beyond_max", a.seconds_elevator_beyond_max},
          {"seconds_elevator_rate_beyond_max", a.seconds_elevator_rate_beyond_max},
          {"feasible", a.feasible},
          {"feasible_with_rate_limit", a.feasible_with_rate_limit}};
}

RunSummary summarize(const SimulationResult& r, const Plant& plant, double fallback_pitch_rad) {
  RunSummary summary =
      summary_of(r, plant.actuators().limits, fallback_pitch_rad).summary(r.failure);
  summary.within_limits = r.within_limits;
  return summary;
}

nlohmann::json to_json(const RunSummary& s) {
  nlohmann::json j = {{"max_total_error_m", s.tracking.max_total_error_m},
                      {"rms_total_error_m", s.tracking.rms_total_error_m},
                      {"max_pitch_deviation_rad", s.tracking.max_pitch_deviation_rad},
                      {"simulated_s", s.simulated_s}};
  if (s.actuators) {
    const nlohmann::json a = to_json(*s.actuators);
    for (const char* key : {"peak_thrust_to_weight", "min_thrust_to_weight", "peak_elevator_deg",
                            "peak_elevator_rate_degps", "feasible", "feasible_with_rate_limit"}) {
      j[key] = a[key];
    }
    j["seconds_beyond_limits"] = {{"thrust_above_max", s.actuators->seconds_thrust_above_max},
                                  {"thrust_below_min", s.actuators->seconds_thrust_below_min},
                                  {"elevator", s.actuators->seconds_elevator_beyond_max},
                                  {"elevator_rate", s.actuators->seconds_elevator_rate_beyond_max}};
  }
  j["diverged_at_s"] = s.failure ? nlohmann::json(s.failure->time_s) : nlohmann::json(nullptr);
  j["divergence_reason"] = s.failure ? nlohmann::json(s.failure->message) : nlohmann::json(nullptr);
  j["failure_kind"] = s.failure ? nlohmann::json(to_string(s.failure->kind)) : nlohmann::json("ok");
  return j;
}

CsvTable trajectory_table(const SimulationResult& r) {
  CsvTable table({"t_s", "X_m", "Z_m", "Xc_m", "Zc_m", "Vx_mps", "Vz_mps", "ex_m", "ez_m",
                  "total_error_m", "theta_rad", "theta_dot_radps", "u_x", "u_m_radps2", "v_x_g",
                  "v_z_g", "delta_e_rad", "u_x_commanded", "u_m_commanded_radps2"});
  for (const TrajectorySample& s : r.samples) {
    const State si = state_to_si(s.state, r.g);
    const double ex = error_x_m(s, r.g);
    const double ez = error_z_m(s, r.g);
    table.add_row({s.t, si[state_index::x], si[state_index::z], s.command.x, s.command.z,
                   si[state_index::x_dot], si[state_index::z_dot], ex, ez, total_error_m(s, r.g),
                   si[state_index::theta], si[state_index::theta_dot], s.controls.u_x,
                   s.controls.u_m, s.demand.v_x, s.demand.v_z, s.elevator_rad, s.commanded.u_x,
                   s.commanded.u_m});
  }
  return table;
}

}  // namespace ctol
