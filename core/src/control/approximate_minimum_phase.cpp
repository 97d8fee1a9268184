#include "ctol/control/approximate_minimum_phase.hpp"

#include <array>
#include <cmath>

#include <fmt/format.h>
#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/dual.hpp"

namespace ctol {
namespace {

// q = (x', z', theta, theta', u_x, u_x') in the scaled units of the model.
template <class T>
using Extended = std::array<T, 6>;
constexpr int kThetaDot = 3, kThrust = 4, kThrustRate = 5;

// y'' = a(q): eqs (6)-(7) of the design model (u_m has no effect with eps = 0).
template <class T>
std::array<T, 2> output_acceleration(const ScaledModel& m, const Extended<T>& q) {
  const FlightPathOf<T> p = flight_path_of(q[0], q[1], q[2]);
  const AccelerationsOf<T> a = accelerations(m, p, q[3], q[kThrust], T(0.0));
  return {a.x_ddot, a.z_ddot};
}

// f0(q) = (a, theta', 0, u_x', 0): dq/dt with both new inputs (u_m, w) at zero.
template <class T>
Extended<T> drift(const ScaledModel& m, const Extended<T>& q) {
  const std::array<T, 2> a = output_acceleration(m, q);
  return {a[0], a[1], q[kThetaDot], T(0.0), q[kThrustRate], T(0.0)};
}

// y''' = h3(q) = (da/dq) f0(q), exact: a along the dual direction f0(q).
template <class T>
std::array<T, 2> output_jerk(const ScaledModel& m, const Extended<T>& q) {
  const Extended<T> f = drift(m, q);
  Extended<Dual<T>> moving;
  for (std::size_t i = 0; i < q.size(); ++i) moving[i] = Dual<T>(q[i], f[i]);
  const std::array<Dual<T>, 2> a = output_acceleration(m, moving);
  return {a[0].derivative, a[1].derivative};
}

// (dh3/dq) direction at q: h3 on duals, which nests a second dual inside output_jerk.
Eigen::Vector2d jerk_derivative(const ScaledModel& m, const Extended<double>& q,
                                const Extended<double>& direction) {
  Extended<Dual<double>> moving;
  for (std::size_t i = 0; i < q.size(); ++i) moving[i] = Dual<double>(q[i], direction[i]);
  const std::array<Dual<double>, 2> h = output_jerk(m, moving);
  return {h[0].derivative, h[1].derivative};
}

Extended<double> unit(int index) {
  Extended<double> e{};
  e[static_cast<std::size_t>(index)] = 1.0;
  return e;
}

}  // namespace

ScaledModel minimum_phase_approximation(const ScaledModel& model) {
  ScaledModel m = model;
  m.eps = 0.0;
  m.K1 = 0.0;
  m.K2_over_m = 0.0;
  return m;
}

TrimPoint level_trim_without_coupling(const ScaledModel& m, double airspeed_mps) {
  if (!(airspeed_mps > 0.0) || !std::isfinite(airspeed_mps)) {
    throw InputError(fmt::format("trim: airspeed {} m/s must be positive", airspeed_mps));
  }
  const double v = airspeed_mps / m.g;
  Eigen::Vector2d unknown(0.05, m.a_d * v * v);  // (theta, u_x), from level-flight drag
  for (int iteration = 0; iteration < 50; ++iteration) {
    Eigen::Matrix2d jacobian;
    Eigen::Vector2d residual;
    for (int column = 0; column < 2; ++column) {
      const Dual<double> theta(unknown[0], column == 0 ? 1.0 : 0.0);
      const Dual<double> thrust(unknown[1], column == 1 ? 1.0 : 0.0);
      const std::array<Dual<double>, 2> a =
          output_acceleration(m, Extended<Dual<double>>{v, 0.0, theta, 0.0, thrust, 0.0});
      residual = {a[0].value, a[1].value};
      jacobian.col(column) << a[0].derivative, a[1].derivative;
    }
    const Eigen::Vector2d step = jacobian.fullPivLu().solve(residual);
    unknown -= step;
    if (step.cwiseAbs().maxCoeff() < 1e-15 && std::isfinite(unknown.sum())) {
      TrimPoint trim;
      trim.airspeed_mps = airspeed_mps;
      trim.theta = unknown[0];
      trim.controls = {unknown[1], 0.0};
      trim.state << 0.0, v, 0.0, 0.0, unknown[0], 0.0;
      return trim;
    }
  }
  throw InputError(
      fmt::format("trim without coupling: no level trim found at {} m/s", airspeed_mps));
}

ApproximateMinimumPhaseController::ApproximateMinimumPhaseController(
    const ScaledModel& model, std::shared_ptr<const Command> command, double lambda,
    double initial_thrust)
    : design_(minimum_phase_approximation(model)),
      command_(std::move(command)),
      lambda_(lambda),
      initial_thrust_(initial_thrust) {
  if (!command_) throw InputError("approximate minimum phase controller: no command given");
  if (!(lambda > 0.0) || !std::isfinite(lambda)) {
    throw InputError(fmt::format(
        "approximate minimum phase controller: lambda = {} must be positive (1/s)", lambda));
  }
  if (!std::isfinite(initial_thrust)) {
    throw InputError("approximate minimum phase controller: initial thrust is not finite");
  }
  command_->higher_derivatives(0.0);  // refuses, up front, a command without them
}

nlohmann::json ApproximateMinimumPhaseController::parameters() const {
  return {{"lambda_per_s", lambda_},
          {"error_poles", fmt::format("(s + {})^4 for x and z", lambda_)},
          {"initial_thrust_ux", initial_thrust_},
          {"design_model", to_json(design_)},
          {"command", command_->describe()}};
}

std::vector<double> ApproximateMinimumPhaseController::initial_state(double, const State&) const {
  return {initial_thrust_, 0.0};
}

ControllerOutput ApproximateMinimumPhaseController::evaluate(double t, const Measurement& plant,
                                                             const CommandPoint& command,
                                                             std::span<const double> own,
                                                             std::span<double> derivative) const {
  using namespace state_index;
  const State& s = plant.state;
  const Extended<double> q{s[x_dot], s[z_dot], s[theta], s[theta_dot], own[0], own[1]};
  const std::array<double, 2> a = output_acceleration(design_, q);
  const std::array<double, 2> jerk = output_jerk(design_, q);
  const Eigen::Vector2d drift_term = jerk_derivative(design_, q, drift(design_, q));
  Eigen::Matrix2d decoupling;
  decoupling << jerk_derivative(design_, q, unit(kThetaDot)),
      jerk_derivative(design_, q, unit(kThrustRate));

  const CommandPoint c = scaled(command, design_.g);
  const CommandHigherDerivatives h = scaled(command_->higher_derivatives(t), design_.g);
  const double l = lambda_, l2 = l * l, l3 = l2 * l, l4 = l2 * l2;
  // (s + lambda)^4 on each output's error.
  auto wanted = [&](double e, double e1, double e2, double e3, double y4) {
    return y4 - 4.0 * l * e3 - 6.0 * l2 * e2 - 4.0 * l3 * e1 - l4 * e;
  };
  const Eigen::Vector2d v(
      wanted(s[x] - c.x, s[x_dot] - c.x_dot, a[0] - c.x_ddot, jerk[0] - h.x_dddot, h.x_ddddot),
      wanted(s[z] - c.z, s[z_dot] - c.z_dot, a[1] - c.z_ddot, jerk[1] - h.z_dddot, h.z_ddddot));
  const double determinant = decoupling.determinant();
  if (!(std::abs(determinant) > 1e-12 * decoupling.cwiseAbs().maxCoeff()) ||
      !std::isfinite(determinant)) {
    throw TransformError(fmt::format(
        "approximate minimum phase controller: decoupling matrix singular (det {:.3g}) at "
        "t = {:.6f} s, theta = {:.6g} rad, u_x = {:.6g}",
        determinant, t, s[theta], own[0]));
  }
  const Eigen::Vector2d inputs = decoupling.inverse() * (v - drift_term);  // (u_m, w)
  derivative[0] = own[1];
  derivative[1] = inputs[1];
  return {{own[0], inputs[0]}, {a[0], a[1]}};
}

}  // namespace ctol
