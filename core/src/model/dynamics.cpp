#include "ctol/model/dynamics.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {

FlightPath flight_path(const State& s) {
  const FlightPath p =
      flight_path_of(s[state_index::x_dot], s[state_index::z_dot], s[state_index::theta]);
  if (!(p.v > 0.0) || !std::isfinite(p.v)) {
    throw TransformError(
        fmt::format("airspeed v = {} is not positive: flight-path angle undefined at state "
                    "(x, x', z, z', theta, theta') = ({})",
                    p.v, fmt::join(s.data(), s.data() + 6, ", ")));
  }
  return p;
}

double drag_expanded_eq10(const ScaledModel& m, const FlightPath& p, double theta_dot,
                          const Controls& u) {
  const double v2 = p.v * p.v;
  const double aero = m.a_l * v2 * (1.0 + m.c * p.alpha);
  const double coupling = m.K1 * p.cos_gamma + m.K2_over_m * p.v * theta_dot;
  const double control = m.eps * u.u_m - m.K1 * u.u_x * p.sin_alpha;
  const double one_plus_c_alpha = 1.0 + m.c * p.alpha;
  return m.a_d * v2 * (1.0 + m.b * one_plus_c_alpha * one_plus_c_alpha) +
         (2.0 * m.K3 / v2) * (aero - coupling) * control +
         (m.K3 / v2) * (control * control + coupling * coupling - 2.0 * aero * coupling);
}

Accelerations accelerations(const ScaledModel& m, const State& s, const Controls& u) {
  return accelerations(m, flight_path(s), s[state_index::theta_dot], u.u_x, u.u_m);
}

// Eqs (6)-(8).
State state_derivative(const ScaledModel& m, const State& s, const Controls& u) {
  return state_derivative(m, s, flight_path(s), u);
}

State state_derivative(const ScaledModel& m, const State& s, const FlightPath& p,
                       const Controls& u) {
  const Accelerations a = accelerations(m, p, s[state_index::theta_dot], u.u_x, u.u_m);
  State d;
  d << s[state_index::x_dot], a.x_ddot, s[state_index::z_dot], a.z_ddot, s[state_index::theta_dot],
      u.u_m;
  return d;
}

Measurement measure(const State& s) {
  return {s, flight_path(s)};
}

State state_from_si(const State& si, double g) {
  State s = si;
  s.head<4>() /= g;
  return s;
}

State state_to_si(const State& scaled, double g) {
  State s = scaled;
  s.head<4>() *= g;
  return s;
}

}  // namespace ctol
