// Calibration of the three coefficients that no public DC-8 source gives to the three targets
// the paper itself fixes (docs/reconstruction.md, Calibration targets).
#pragma once

#include "ctol/model/aircraft.hpp"

namespace ctol {

struct CalibrationTargets {
  double eps = -0.23;                        // paper: nominal |eps| = 0.23, negative
  double airspeed_mps = 130.0;               // the Fig 5-7 flight condition
  double trim_theta_rad = 0.0227;            // paper's initial pitch, level trim at 130 m/s
  double zero_dynamics_coefficient = 42.64;  // A(3,2) of eq (24) implied by the printed gains
};

struct CalibrationResult {
  AircraftData aircraft;
  double trim_theta_rad = 0.0;
  double zero_dynamics_coefficient = 0.0;
  double eps = 0.0;
  int newton_iterations = 0;
};

// Sets CL_delta_e (closed form, from eps), then Cm_alpha and CL0 (Newton on trim pitch and
// A(3,2)); every other field of `base` is kept. Throws DesignError if Newton does not converge.
CalibrationResult calibrate(const AircraftData& base, const CalibrationTargets& targets = {});

}  // namespace ctol
