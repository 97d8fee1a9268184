// What the true aircraft does at one sample of a run, in SI (angles in rad): speed,
// flight-path angle, angle of attack, lift, drag and the normal load factor, computed from the
// plant's own state, applied controls and forces (eqs (6)-(10)). The specification's verdict
// and every table of a run read these numbers from this one function.
#pragma once

#include "ctol/model/plant.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

struct FlightQuantities {
  double t_s = 0.0;
  double airspeed_mps = 0.0;           // V = g |(x', z')|
  double flight_path_angle_rad = 0.0;  // gamma = atan2(z', x')
  double angle_of_attack_rad = 0.0;    // alpha = theta - gamma
  double pitch_rad = 0.0;              // theta
  double pitch_rate_radps = 0.0;       // theta'
  double lift_over_weight = 0.0;       // L' = L/(m g), eq (9) with the applied controls
  double drag_over_weight = 0.0;       // D' = D/(m g), eq (10)
  double thrust_to_weight = 0.0;       // u_x = T/(m g), applied
  // Normal load factor in g as 14 CFR 25.321(a) defines it: the aerodynamic force normal to the
  // body's longitudinal axis over the weight, n_z = L' cos(alpha) + D' sin(alpha).
  double load_factor_g = 0.0;
  // The force normal to the flight path (lift and the thrust's normal part) over the weight,
  // n_path = L' + u_x sin(alpha) = cos(gamma) + V gamma'/g: 1 in level flight, 1 + V q/g in a
  // steady pull-up through the horizontal.
  double path_load_factor_g = 0.0;
  // The elevator angle of the applied controls (ElevatorMap through the plant); NaN when the
  // plant does not know its elevator.
  double elevator_rad = 0.0;
};

// The quantities of one sample of a run of `plant`. Throws TransformError where the speed is 0.
FlightQuantities flight_quantities(const Plant& plant, const TrajectorySample& sample);

}  // namespace ctol
