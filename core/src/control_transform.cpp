#include "ctol/control_transform.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ctol/errors.hpp"

namespace ctol {

ThrustQuadratic thrust_quadratic(const ScaledModel& m, const FlightPath& p, const Demand& d) {
  ThrustQuadratic q;
  q.normal = (d.v_z + 1.0) * p.cos_gamma - d.v_x * p.sin_gamma;
  q.tangential = d.v_x * p.cos_gamma + (d.v_z + 1.0) * p.sin_gamma;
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
  u.u_x = physical_thrust_root(q);
  u.u_m = (q.normal - lift_without_controls(m, p, theta_dot) - (1.0 - m.K1) * u.u_x * p.sin_alpha) /
          m.eps;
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
