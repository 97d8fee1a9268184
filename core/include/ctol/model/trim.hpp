// Level-flight trim: the equilibrium of eqs (6)-(8) with gamma = 0, theta' = 0, at a given speed.
#pragma once

#include "ctol/model/dynamics.hpp"

namespace ctol {

struct TrimPoint {
  double airspeed_mps = 0.0;
  double theta = 0.0;  // rad; equal to alpha in level flight
  Controls controls;   // u_m = 0 there, u_x the scaled thrust
  State state;         // (0, v, 0, 0, theta, 0), scaled
};

// Solves u_m(theta) = 0 of the transform with (v_x, v_z) = (0, 0) by bisection on
// [-0.5, 0.5] rad (u_m is monotone there for any sensible data), to machine precision.
// Throws InputError when the airspeed is not positive or no trim lies in that range.
TrimPoint trim_level_flight(const ScaledModel& model, double airspeed_mps);

}  // namespace ctol
