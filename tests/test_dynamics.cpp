// Eqs (6)-(10): the compact drag equals the printed expansion; SI conversions; nonminimum phase.
#include <cmath>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/dynamics.hpp"
#include "ctol/model/trim.hpp"

using namespace ctol;

TEST_CASE("dynamics: compact drag D' = a_d v^2 + (K3/v^2) L'^2 equals the printed eq (10)",
          "[dynamics]") {
  const ScaledModel m = scale(dc8_default());
  for (double speed : {60.0, 130.0, 250.0}) {
    for (double alpha : {-0.3, 0.0, 0.2}) {
      for (double gamma : {-0.3, 0.1}) {
        for (double theta_dot : {-1.0, 0.5}) {
          State s;
          const double v = speed / m.g;
          s << 0, v * std::cos(gamma), 0, v * std::sin(gamma), alpha + gamma, theta_dot;
          const FlightPath p = flight_path(s);
          const Controls u{0.3, -0.7};
          const double L = lift(m, p, theta_dot, u);
          CHECK(drag(m, p.v, L) == Approx(drag_expanded_eq10(m, p, theta_dot, u)).epsilon(1e-12));
        }
      }
    }
  }
}

TEST_CASE("dynamics: flight path of a state", "[dynamics]") {
  State s;
  s << 0, 10, 0, 10, 0.9, 0;
  const FlightPath p = flight_path(s);
  CHECK(p.v == Approx(std::sqrt(200.0)));
  CHECK(p.gamma == Approx(M_PI / 4));
  CHECK(p.alpha == Approx(0.9 - M_PI / 4));
  s[state_index::x_dot] = 0;
  s[state_index::z_dot] = 0;
  CHECK_THROWS_AS(flight_path(s), TransformError);
}

TEST_CASE("dynamics: SI conversions are inverse and use the model's g", "[dynamics]") {
  State si;
  si << 100.0, 130.0, -20.0, 3.0, 0.02, 0.1;
  const double g = 9.80665;
  const State scaled = state_from_si(si, g);
  CHECK(scaled[state_index::x_dot] == Approx(130.0 / g));
  CHECK(scaled[state_index::theta] == 0.02);
  CHECK((state_to_si(scaled, g) - si).norm() < 1e-12);
}

TEST_CASE("dynamics: nonminimum phase, a nose-up moment first pushes the aircraft down",
          "[dynamics]") {
  const ScaledModel m = scale(dc8_default());
  const TrimPoint trim = trim_level_flight(m, 130.0);
  Controls step = trim.controls;
  step.u_m += 0.05;  // positive pitching moment: elevator trailing edge up, lift lost
  State s = trim.state;
  const double z_ddot_0 = state_derivative(m, s, step)[state_index::z_dot];
  CHECK(z_ddot_0 < 0.0);
  // Integrate (RK4, 1 ms) until the pitch-up has raised the lift: z'' then turns positive.
  double z_ddot = z_ddot_0;
  const double h = 1e-3;
  for (int i = 0; i < 2000 && z_ddot <= 0.0; ++i) {
    const State k1 = state_derivative(m, s, step);
    const State k2 = state_derivative(m, s + 0.5 * h * k1, step);
    const State k3 = state_derivative(m, s + 0.5 * h * k2, step);
    const State k4 = state_derivative(m, s + h * k3, step);
    s += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    z_ddot = state_derivative(m, s, step)[state_index::z_dot];
  }
  CHECK(z_ddot > 0.0);
}
