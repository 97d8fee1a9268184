// The control transform (11)-(14) derived from (6)-(10): round trip and errors.
#include <cmath>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/control_transform.hpp"

using namespace ctol;
using Catch::Matchers::Contains;

TEST_CASE("control transform: transform then dynamics returns the demand to 1e-10",
          "[control_transform]") {
  const ScaledModel m = scale(dc8_default());
  int cases = 0;
  double worst = 0.0;
  for (double speed = 60.0; speed <= 250.0; speed += 23.75) {
    for (double alpha = -0.3; alpha <= 0.3001; alpha += 0.1) {
      for (double gamma = -0.3; gamma <= 0.3001; gamma += 0.15) {
        for (double theta_dot : {-1.0, -0.3, 0.0, 0.4, 1.0}) {
          for (double v_x : {-0.5, 0.0, 0.3}) {
            for (double v_z : {-0.6, 0.0, 0.5, 1.0}) {
              const double v = speed / m.g;
              State s;
              s << 12.0, v * std::cos(gamma), -3.0, v * std::sin(gamma), alpha + gamma, theta_dot;
              const Controls u = transform_controls(m, s, {v_x, v_z});
              const Accelerations a = accelerations(m, s, u);
              const double error = std::max(std::abs(a.x_ddot - v_x), std::abs(a.z_ddot - v_z));
              worst = std::max(worst, error / (1.0 + std::abs(v_x) + std::abs(v_z)));
              ++cases;
            }
          }
        }
      }
    }
  }
  INFO("cases " << cases << ", worst relative error " << worst);
  CHECK(cases > 5000);
  CHECK(worst < 1e-10);
}

TEST_CASE("control transform: the physical root is the one finite as sin(alpha) -> 0",
          "[control_transform]") {
  // At alpha = 0 the quadratic is linear: u = C / beta. Near it the root must approach that value.
  const ScaledModel m = scale(dc8_default());
  const double v = 130.0 / m.g;
  State s;
  s << 0, v, 0, 0, 0.0, 0;
  const FlightPath p = flight_path(s);
  const ThrustQuadratic q = thrust_quadratic(m, p, {0.1, 0.0});
  CHECK(q.a == 0.0);
  CHECK(physical_thrust_root(q) == Approx(q.C / q.beta).epsilon(1e-15));
  s[state_index::theta] = 1e-9;
  const ThrustQuadratic q_small = thrust_quadratic(m, flight_path(s), {0.1, 0.0});
  CHECK(physical_thrust_root(q_small) == Approx(q.C / q.beta).epsilon(1e-7));
  // The other root (beta + sqrt(disc)) / (2a) diverges like 1/alpha^2.
  CHECK((q_small.beta + std::sqrt(q_small.beta * q_small.beta - 4 * q_small.a * q_small.C)) /
            (2 * q_small.a) >
        1e10);
}

TEST_CASE("control transform: errors carry the state and the demand", "[control_transform]") {
  const ScaledModel m = scale(dc8_default());
  State s;
  s << 0, 0, 0, 0, 0.1, 0;
  REQUIRE_THROWS_AS(transform_controls(m, s, {0.0, 0.0}), TransformError);
  REQUIRE_THROWS_WITH(transform_controls(m, s, {0.0, 0.0}),
                      Contains("airspeed") && Contains("state") && Contains("demand"));
  // A forward demand no thrust can give at a large angle of attack: the discriminant is negative.
  s << 0, 60.0 / m.g, 0, 0, 1.2, 0;
  REQUIRE_THROWS_AS(transform_controls(m, s, {40.0, 0.0}), TransformError);
  REQUIRE_THROWS_WITH(transform_controls(m, s, {40.0, 0.0}),
                      Contains("no real thrust") && Contains("demand (v_x, v_z) = (40"));
}

TEST_CASE("control transform: no NaN escapes for non-finite input", "[control_transform]") {
  const ScaledModel m = scale(dc8_default());
  State s;
  s << 0, NAN, 0, 0, 0.1, 0;
  CHECK_THROWS_AS(transform_controls(m, s, {0.0, 0.0}), TransformError);
}
