#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/reference/commands.hpp"

using namespace ctol;

TEST_CASE("commands: the NOE manoeuvre is eq (43) with analytic derivatives", "[commands]") {
  const NoeManeuver noe;
  for (double t : {0.0, 13.0, 60.0, 97.5}) {
    const CommandPoint c = noe.at(t);
    CHECK(c.z == Approx(125.0 * (1 - std::cos(std::numbers::pi * t / 60))).margin(1e-12));
    CHECK(c.x == Approx(130.0 * t));
    // Derivatives against central differences (the command itself uses none).
    const double h = 1e-4;
    if (t > 0.0) {
      CHECK(c.z_dot ==
            Approx((noe.at(t + h).z - noe.at(t - h).z) / (2 * h)).epsilon(1e-7).margin(1e-8));
      CHECK(
          c.z_ddot ==
          Approx((noe.at(t + h).z_dot - noe.at(t - h).z_dot) / (2 * h)).epsilon(1e-6).margin(1e-8));
    }
  }
  CHECK(noe.at(60.0).z == Approx(250.0));
  CHECK(noe.at(120.0).z == 0.0);
  CHECK(noe.at(-3.0).z == 0.0);
  CHECK(noe.at(150.0).z_ddot == 0.0);
}

TEST_CASE("commands: z_c'' jumps by 0.343 m/s^2 at the ends, right-continuously", "[commands]") {
  const NoeManeuver noe;
  const double jump = 125.0 * std::pow(std::numbers::pi / 60, 2);
  CHECK(jump == Approx(0.3427).epsilon(1e-3));
  CHECK(noe.at(0.0).z_ddot == Approx(jump));
  CHECK(noe.at(-1e-12).z_ddot == 0.0);
  CHECK(noe.at(120.0).z_ddot == 0.0);
  CHECK(noe.at(120.0 - 1e-9).z_ddot == Approx(jump).epsilon(1e-6));
  CHECK(noe.breakpoints() == std::vector<double>{0.0, 120.0});
}

TEST_CASE("commands: the speed step of Fig 2", "[commands]") {
  const NoeManeuver step({.speed_mps = 130.0, .speed_before_mps = 100.0});
  CHECK(step.at(-1.0).x_dot == 100.0);
  CHECK(step.at(0.0).x_dot == 130.0);
  CHECK(step.at(0.0).x == 0.0);
  CHECK(step.at(2.0).x == 260.0);
}

TEST_CASE("commands: scaled units and bad parameters", "[commands]") {
  const CommandPoint c = scaled(LevelFlight(130.0).at(2.0), 9.80665);
  CHECK(c.x_dot == Approx(130.0 / 9.80665));
  CHECK(c.x == Approx(260.0 / 9.80665));
  CHECK_THROWS_AS(LevelFlight(0.0), InputError);
  CHECK_THROWS_AS(NoeManeuver({.duration_s = -1.0}), InputError);
  CHECK_THROWS_AS(NoeManeuver({.speed_mps = std::nan("")}), InputError);
}
