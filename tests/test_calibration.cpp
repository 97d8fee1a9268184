// The default DC-8 set meets the calibration targets (docs/reconstruction.md, Calibration targets).
#include <cmath>

#include <catch2/catch.hpp>

#include "ctol/model/calibration.hpp"
#include "ctol/model/normal_form.hpp"

using namespace ctol;

TEST_CASE("calibration: the default data set meets the paper's targets", "[calibration]") {
  const ScaledModel m = scale(dc8_default());
  CHECK(m.eps == Approx(-0.23).epsilon(1e-6));
  const NominalSystem n = nominal_system(m, 130.0);
  CHECK(n.trim.theta == Approx(0.0227).epsilon(0.02));
  CHECK(n.A(3, 2) == Approx(42.64).epsilon(0.05));
}

TEST_CASE("calibration: re-running it reproduces the stored coefficients", "[calibration]") {
  const AircraftData stored = dc8_default();
  AircraftData start = stored;
  start.CL_delta_e.value = 0.2;  // start away from the answer: the result must not depend on it
  start.Cm_alpha.value = -1.0;
  start.CL0.value = 0.25;
  const CalibrationResult result = calibrate(start);
  CHECK(result.eps == Approx(-0.23).epsilon(1e-12));
  CHECK(result.trim_theta_rad == Approx(0.0227).epsilon(1e-10));
  CHECK(result.zero_dynamics_coefficient == Approx(42.64).epsilon(1e-10));
  CHECK(result.aircraft.CL_delta_e.value == Approx(stored.CL_delta_e.value).epsilon(1e-9));
  CHECK(result.aircraft.Cm_alpha.value == Approx(stored.Cm_alpha.value).epsilon(1e-9));
  CHECK(result.aircraft.CL0.value == Approx(stored.CL0.value).epsilon(1e-9));
}
