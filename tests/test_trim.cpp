#include <cmath>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/trim.hpp"

using namespace ctol;

TEST_CASE("trim: the level trim is an equilibrium of eqs (6)-(8) to 1e-12", "[trim]") {
  const ScaledModel m = scale(dc8_default());
  for (double speed : {80.0, 100.0, 130.0, 200.0}) {
    const TrimPoint trim = trim_level_flight(m, speed);
    const State derivative = state_derivative(m, trim.state, trim.controls);
    INFO(speed << " m/s: theta " << trim.theta);
    CHECK(std::abs(derivative[state_index::x_dot]) < 1e-12);
    CHECK(std::abs(derivative[state_index::z_dot]) < 1e-12);
    CHECK(std::abs(derivative[state_index::theta_dot]) < 1e-12);
    CHECK(trim.controls.u_x > 0.0);
  }
}

TEST_CASE("trim: slower flight needs more pitch", "[trim]") {
  const ScaledModel m = scale(dc8_default());
  CHECK(trim_level_flight(m, 100.0).theta > trim_level_flight(m, 130.0).theta);
}

TEST_CASE("trim: impossible requests are errors", "[trim]") {
  const ScaledModel m = scale(dc8_default());
  CHECK_THROWS_AS(trim_level_flight(m, 0.0), InputError);
  CHECK_THROWS_AS(trim_level_flight(m, -5.0), InputError);
  CHECK_THROWS_AS(trim_level_flight(m, 20.0), InputError);  // would need |theta| > 0.5 rad
}
