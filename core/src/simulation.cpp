#include "ctol/simulation.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/errors.hpp"

namespace ctol {
namespace {

State as_state(std::span<const double> y) {
  return Eigen::Map<const State>(y.data());
}

std::string describe_state(const State& s) {
  return fmt::format("(x, x', z, z', theta, theta') = ({:.6g})",
                     fmt::join(s.data(), s.data() + 6, ", "));
}

}  // namespace

SimulationResult simulate_closed_loop(const TrackingController& controller,
                                      const State& initial_state,
                                      const SimulationOptions& options) {
  if (!(options.duration_s > 0.0) || !(options.output_step_s > 0.0)) {
    throw InputError(fmt::format("simulation: duration {} s and output step {} s must be positive",
                                 options.duration_s, options.output_step_s));
  }
  if (!initial_state.allFinite()) {
    throw InputError("simulation: initial state is not finite: " + describe_state(initial_state));
  }
  const ScaledModel& model = controller.model();
  const double g = model.g;
  const double t0 = options.start_s;
  const auto count =
      static_cast<std::size_t>(std::llround(options.duration_s / options.output_step_s));
  std::vector<double> output_times(count + 1);
  for (std::size_t i = 0; i <= count; ++i) {
    output_times[i] = t0 + static_cast<double>(i) * options.output_step_s;
  }

  auto right_hand_side = [&](double t, std::span<const double> y, std::span<double> dydt) {
    const State s = as_state(y);
    Controls u;
    try {
      u = controller.controls(t, s);
    } catch (const TransformError& e) {
      throw SimulationError(fmt::format("at t = {:.6f} s: {}", t, e.what()));
    }
    Eigen::Map<State>(dydt.data()) = state_derivative(model, s, u);
  };

  SimulationResult result;
  result.g = g;
  result.samples.reserve(count + 1);
  auto observer = [&](double t, std::span<const double> y) {
    TrajectorySample sample;
    sample.t = t;
    sample.state = as_state(y);
    sample.command = controller.command().at(t);
    try {
      sample.controls = controller.controls(t, sample.state, &sample.demand);
    } catch (const TransformError& e) {
      throw SimulationError(fmt::format("at t = {:.6f} s: {}", t, e.what()));
    }
    const double ex = sample.state[state_index::x] * g - sample.command.x;
    const double ez = sample.state[state_index::z] * g - sample.command.z;
    const double pitch = sample.state[state_index::theta];
    if (std::abs(pitch) > options.max_abs_pitch_rad) {
      throw SimulationError(
          fmt::format("diverged at t = {:.3f} s: |pitch| {:.4g} rad > {} rad; "
                      "state {}",
                      t, std::abs(pitch), options.max_abs_pitch_rad, describe_state(sample.state)));
    }
    if (std::hypot(ex, ez) > options.max_tracking_error_m) {
      throw SimulationError(fmt::format(
          "diverged at t = {:.3f} s: tracking error {:.4g} m > {} m; "
          "state {}",
          t, std::hypot(ex, ez), options.max_tracking_error_m, describe_state(sample.state)));
    }
    result.samples.push_back(sample);
  };

  const std::vector<double> breakpoints = controller.command().breakpoints();
  result.statistics =
      integrate_ode(6, right_hand_side, t0, std::span<const double>(initial_state.data(), 6),
                    output_times, breakpoints, observer, options.ode);
  return result;
}

TrackingMetrics tracking_metrics(const SimulationResult& r) {
  TrackingMetrics m;
  for (const TrajectorySample& s : r.samples) {
    const double ex = s.state[state_index::x] * r.g - s.command.x;
    const double ez = s.state[state_index::z] * r.g - s.command.z;
    const double total = std::hypot(ex, ez);
    if (total > m.max_total_error_m) {
      m.max_total_error_m = total;
      m.time_of_max_total_error_s = s.t;
    }
    m.max_abs_ex_m = std::max(m.max_abs_ex_m, std::abs(ex));
    m.max_abs_ez_m = std::max(m.max_abs_ez_m, std::abs(ez));
    m.max_abs_ux = std::max(m.max_abs_ux, std::abs(s.controls.u_x));
    m.max_abs_um = std::max(m.max_abs_um, std::abs(s.controls.u_m));
  }
  return m;
}

nlohmann::json to_json(const TrackingMetrics& m) {
  return {{"max_total_error_m", m.max_total_error_m},
          {"max_abs_ex_m", m.max_abs_ex_m},
          {"max_abs_ez_m", m.max_abs_ez_m},
          {"time_of_max_total_error_s", m.time_of_max_total_error_s},
          {"max_abs_ux", m.max_abs_ux},
          {"max_abs_um_radps2", m.max_abs_um}};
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

CsvTable trajectory_table(const SimulationResult& r) {
  CsvTable table({"t_s", "X_m", "Z_m", "Xc_m", "Zc_m", "Vx_mps", "Vz_mps", "ex_m", "ez_m",
                  "total_error_m", "theta_rad", "theta_dot_radps", "u_x", "u_m_radps2", "v_x_g",
                  "v_z_g"});
  for (const TrajectorySample& s : r.samples) {
    const State si = state_to_si(s.state, r.g);
    const double ex = si[state_index::x] - s.command.x;
    const double ez = si[state_index::z] - s.command.z;
    table.add_row({s.t, si[state_index::x], si[state_index::z], s.command.x, s.command.z,
                   si[state_index::x_dot], si[state_index::z_dot], ex, ez, std::hypot(ex, ez),
                   si[state_index::theta], si[state_index::theta_dot], s.controls.u_x,
                   s.controls.u_m, s.demand.v_x, s.demand.v_z});
  }
  return table;
}

}  // namespace ctol
