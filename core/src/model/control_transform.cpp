#include "ctol/model/control_transform.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {

namespace {

// The printed (14), delta u^2 + b u + c = 0 (slip quadratic_14), in the form a u^2 - beta u + C:
//   delta = K3 (sin(alpha)/v)^2 cos(alpha),  b = (K3/v^2) sin(2 alpha) N - cos^2(alpha),
//   c = (K3/v^2) N^2 cos(alpha) + N sin(alpha) + (v_z + 1) sin(theta) + v_x cos(theta)
//       + a_d v^2 cos(alpha),
// with N = (v_z + 1) cos(gamma) - v_x sin(gamma). It is not the derived quadratic times
// cos(alpha): the sign of the N term of b differs, and c has 2 N sin(alpha) more than
// (k N^2 + a_d v^2 + T) cos(alpha), since (v_z + 1) sin(theta) + v_x cos(theta) =
// N sin(alpha) + T cos(alpha).
void printed_quadratic_14(const ScaledModel& m, const FlightPath& p, const Demand& d,
                          ThrustQuadratic& q) {
  const double v2 = p.v * p.v;
  const double k = m.K3 / v2;
  const double s = p.sin_alpha, co = p.cos_alpha;
  q.a = k * s * s * co;
  q.beta = -(k * (2.0 * s * co) * q.normal - co * co);
  q.C = k * q.normal * q.normal * co + q.normal * s + (d.v_z + 1.0) * p.sin_theta +
        d.v_x * p.cos_theta + m.a_d * v2 * co;
}

}  // namespace

ThrustQuadratic thrust_quadratic(const ScaledModel& m, const FlightPath& p, const Demand& d) {
  ThrustQuadratic q;
  q.normal = (d.v_z + 1.0) * p.cos_gamma - d.v_x * p.sin_gamma;
  q.tangential = d.v_x * p.cos_gamma + (d.v_z + 1.0) * p.sin_gamma;
  if (m.slips.quadratic_14) {
    printed_quadratic_14(m, p, d, q);
    return q;
  }
  const double v2 = p.v * p.v;
  const double k = m.K3 / v2;
  q.a = k * p.sin_alpha * p.sin_alpha;
  q.beta = p.cos_alpha + 2.0 * k * q.normal * p.sin_alpha;
  q.C = k * q.normal * q.normal + m.a_d * v2 + q.tangential;
  return q;
}

double physical_thrust_root(const ThrustQuadratic& q) {
  const double discriminant = q.beta * q.beta - 4.0 * q.a * q.C;
  if (!(discriminant >= 0.0)) {
    throw TransformError(
        fmt::format("no real thrust achieves the demand: discriminant of (14) is {} (a = {}, beta "
                    "= {}, C = {})",
                    discriminant, q.a, q.beta, q.C));
  }
  const double denominator = q.beta + std::copysign(std::sqrt(discriminant), q.beta);
  if (denominator == 0.0) {
    throw TransformError("thrust quadratic (14) is degenerate: beta = 0 and discriminant = 0");
  }
  return 2.0 * q.C / denominator;
}

Controls transform_controls(const ScaledModel& m, const FlightPath& p, double theta_dot,
                            const Demand& d) {
  const ThrustQuadratic q = thrust_quadratic(m, p, d);
  Controls u;
  if (m.slips.quadratic_14) {
    try {
      u.u_x = physical_thrust_root(q);
    } catch (const TransformError& e) {
      throw TransformError(fmt::format("printed (14) (slip quadratic_14): {}", e.what()));
    }
  } else {
    u.u_x = physical_thrust_root(q);
  }
  if (!m.slips.any()) {
    u.u_m =
        (q.normal - lift_without_controls(m, p, theta_dot) - (1.0 - m.K1) * u.u_x * p.sin_alpha) /
        m.eps;
    return u;
  }
  // The printed (13): k2_13 drops the (K2/m) v theta' term of the lift, thrust_13 has
  // +(1 + K1) u_x sin(alpha) where the derived equation has -(1 - K1) u_x sin(alpha).
  const double lift_rate = m.slips.k2_13 ? 0.0 : theta_dot;
  const double thrust_term =
      m.slips.thrust_13 ? (1.0 + m.K1) * u.u_x * p.sin_alpha : -(1.0 - m.K1) * u.u_x * p.sin_alpha;
  u.u_m = (q.normal - lift_without_controls(m, p, lift_rate) + thrust_term) / m.eps;
  return u;
}

Controls transform_controls(const ScaledModel& m, const State& s, const Demand& d) {
  try {
    return transform_controls(m, flight_path(s), s[state_index::theta_dot], d);
  } catch (const TransformError& e) {
    throw TransformError(
        fmt::format("control transform: {}; at state (x, x', z, z', theta, theta') = ({:.6g}), "
                    "demand (v_x, v_z) = ({:.6g}, {:.6g})",
                    e.what(), fmt::join(s.data(), s.data() + 6, ", "), d.v_x, d.v_z));
  }
}

Controls transform_controls(const ScaledModel& m, const State& s, const FlightPath& p,
                            const Demand& d) {
  try {
    return transform_controls(m, p, s[state_index::theta_dot], d);
  } catch (const TransformError& e) {
    throw TransformError(
        fmt::format("control transform: {}; at state (x, x', z, z', theta, theta') = ({:.6g}), "
                    "demand (v_x, v_z) = ({:.6g}, {:.6g})",
                    e.what(), fmt::join(s.data(), s.data() + 6, ", "), d.v_x, d.v_z));
  }
}

}  // namespace ctol
