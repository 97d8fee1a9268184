#include "ctol/model/normal_form.hpp"

#include <cmath>

#include <nlohmann/json.hpp>

#include "ctol/model/control_transform.hpp"

namespace ctol {

// With G := eps u_m = N - L0 - (1 - K1) u_x s  (eq (13) derived, s = sin(alpha)) and the thrust
// quadratic q(u, alpha, N, T) = k s^2 u^2 - (cos(alpha) + 2 k N s) u + (k N^2 + a_d v^2 + T) = 0,
// the partial derivatives of u_x follow from q = 0: u_alpha = -q_alpha/q_u, u_N = -q_N/q_u,
// u_T = -1/q_u. At level trim (gamma = 0, v_x = v_z = 0, N = 1, T = 0, theta' = 0):
//   theta:  alpha_theta = 1                    -> G_theta = -a_l c v^2 - (1-K1)(s u_alpha + cos u)
//   theta': L0 has -(K2/m) v theta'             -> G_theta' = (K2/m) v
//   v_z:    N_vz = cos(gamma) = 1, T_vz = 0     -> G_vz = 1 - (1-K1) s u_N
//   z':     gamma_z' = 1/v, alpha_z' = -1/v, N_gamma = 0, T_gamma = 1, v_z' = 0 at z' = 0
//           -> G_z' = a_l c v - ((1-K1)/v) (s (u_T - u_alpha) - cos u)
// and each entry of the pitch row is G_./eps.
namespace {

NominalSystem derived_nominal_system(const ScaledModel& m, double airspeed_mps) {
  NominalSystem n;
  n.trim = trim_level_flight(m, airspeed_mps);
  const double v = airspeed_mps / m.g;
  const double s = std::sin(n.trim.theta);
  const double co = std::cos(n.trim.theta);
  const double u = n.trim.controls.u_x;
  const double k = m.K3 / (v * v);
  const double N = 1.0;
  const double q_u = 2.0 * k * s * s * u - (co + 2.0 * k * N * s);
  const double q_alpha = 2.0 * k * s * co * u * u - (-s + 2.0 * k * N * co) * u;
  const double q_N = -2.0 * k * s * u + 2.0 * k * N;
  const double u_alpha = -q_alpha / q_u;
  const double u_N = -q_N / q_u;
  const double u_T = -1.0 / q_u;
  const double one_minus_K1 = 1.0 - m.K1;

  const double G_theta = -m.a_l * m.c * v * v - one_minus_K1 * (s * u_alpha + co * u);
  const double G_theta_dot = m.K2_over_m * v;
  const double G_vz = 1.0 - one_minus_K1 * s * u_N;
  const double G_z_dot = m.a_l * m.c * v - (one_minus_K1 / v) * (s * (u_T - u_alpha) - co * u);

  n.A(0, 1) = 1.0;
  n.A(2, 3) = 1.0;
  n.A(3, 1) = G_z_dot / m.eps;
  n.A(3, 2) = G_theta / m.eps;
  n.A(3, 3) = G_theta_dot / m.eps;
  n.B << 0.0, 1.0, 0.0, G_vz / m.eps;
  return n;
}

// d/dh f(h) at 0 by the five-point central difference: error O(h^4), rounding eps |f| / h.
template <class F>
double five_point_derivative(const F& f, double h) {
  return (-f(2.0 * h) + 8.0 * f(h) - 8.0 * f(-h) + f(-2.0 * h)) / (12.0 * h);
}

}  // namespace

NominalSystem nominal_system_by_differences(const ScaledModel& m, double airspeed_mps) {
  NominalSystem n;
  n.trim = trim_level_flight(m, airspeed_mps);
  const State trim = n.trim.state;
  auto pitch_acceleration = [&](int index, double delta, double v_z) {
    State s = trim;
    s[index] += delta;
    return transform_controls(m, s, Demand{0.0, v_z}).u_m;
  };
  const double h = 1e-4;  // rad, rad/s, g; about 1e-11 relative rounding, 1e-15 truncation
  const double v = trim[state_index::x_dot];
  n.A(0, 1) = 1.0;
  n.A(2, 3) = 1.0;
  n.A(3, 1) = five_point_derivative(
      [&](double d) { return pitch_acceleration(state_index::z_dot, d, 0.0); }, h * v);
  n.A(3, 2) = five_point_derivative(
      [&](double d) { return pitch_acceleration(state_index::theta, d, 0.0); }, h);
  n.A(3, 3) = five_point_derivative(
      [&](double d) { return pitch_acceleration(state_index::theta_dot, d, 0.0); }, h);
  const double b4 = five_point_derivative(
      [&](double d) { return pitch_acceleration(state_index::theta, 0.0, d); }, h);
  n.B << 0.0, 1.0, 0.0, b4;
  return n;
}

NominalSystem nominal_system(const ScaledModel& m, double airspeed_mps) {
  const EquationSlips& slips = m.slips;
  if (!slips.any()) return derived_nominal_system(m, airspeed_mps);
  // A slipped transform has no analytic Jacobian here: differences of the transform it uses.
  NominalSystem n = slips.thrust_13 || slips.k2_13 || slips.quadratic_14
                        ? nominal_system_by_differences(m, airspeed_mps)
                        : derived_nominal_system(m, airspeed_mps);
  if (slips.a42_sign) n.A(3, 1) = -n.A(3, 1);  // the sign slip the printed gains imply
  if (slips.b_24) n.B << 0.0, 1.0, 0.0, 1.0;   // B of (24) as printed
  return n;
}

Eigen::Vector2d zero_dynamics_eigenvalues(const NominalSystem& n) {
  const double a43 = n.A(3, 2);
  const double a44 = n.A(3, 3);
  const double discriminant = a44 * a44 + 4.0 * a43;
  // Real for a saddle (a43 > 0); for a centre or focus the real parts are returned.
  if (discriminant < 0.0) return {0.5 * a44, 0.5 * a44};
  const double root = std::sqrt(discriminant);
  return {0.5 * (a44 - root), 0.5 * (a44 + root)};
}

double zero_dynamics_coefficient_eq18(const ScaledModel& m, double airspeed_mps) {
  const double v = airspeed_mps / m.g;
  return ((1.0 + m.K1) * m.K3 / (v * v) + (m.a_d - m.a_l * m.c) * v * v) / m.eps;
}

nlohmann::json to_json(const NominalSystem& n) {
  nlohmann::json A = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) A.push_back({n.A(i, 0), n.A(i, 1), n.A(i, 2), n.A(i, 3)});
  const Eigen::Vector2d zero = zero_dynamics_eigenvalues(n);
  return {{"A", A},
          {"B", {n.B[0], n.B[1], n.B[2], n.B[3]}},
          {"zero_dynamics_eigenvalues", {zero[0], zero[1]}},
          {"trim_theta_rad", n.trim.theta},
          {"trim_thrust_ux", n.trim.controls.u_x}};
}

}  // namespace ctol
