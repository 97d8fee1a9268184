// The control transform, eqs (11)-(14): desired accelerations (v_x, v_z) -> controls (u_x, u_m).
//
// Derived from eqs (6)-(10) in wind axes (docs/reconstruction.md), not from the printed (13)-(14):
//   N := (v_z + 1) cos(gamma) - v_x sin(gamma) = L' + u_x sin(alpha)        (normal to the path)
//   T := v_x cos(gamma) + (v_z + 1) sin(gamma) = u_x cos(alpha) - D'        (along the path)
// With D' = a_d v^2 + k L'^2, k = K3/v^2, and L' = N - u_x sin(alpha), the second line is the
// quadratic (14):   k s^2 u_x^2 - (cos(alpha) + 2 k N s) u_x + (k N^2 + a_d v^2 + T) = 0,
// s = sin(alpha), and (9) then gives eq (13):
//   eps u_m = N - [a_l v^2 (1 + c alpha) - K1 cos(gamma) - (K2/m) v theta'] - (1 - K1) u_x s.
// A model with printed slips (model.slips, equation_slips.hpp) uses the printed terms instead:
// thrust_13 and k2_13 in (13), quadratic_14 for the whole quadratic (thrust_quadratic).
#pragma once

#include "ctol/model/dynamics.hpp"

namespace ctol {

// Desired accelerations (x'', z'') in g.
struct Demand {
  double v_x = 0.0;
  double v_z = 0.0;
};

// The coefficients of the quadratic (14) in the form a u^2 - beta u + C = 0, and its terms
// (the printed delta, -b, c of (14) when model.slips.quadratic_14).
struct ThrustQuadratic {
  double a = 0.0;           // k sin^2(alpha)
  double beta = 0.0;        // cos(alpha) + 2 k N sin(alpha)
  double C = 0.0;           // k N^2 + a_d v^2 + T
  double normal = 0.0;      // N
  double tangential = 0.0;  // T
};
ThrustQuadratic thrust_quadratic(const ScaledModel& model, const FlightPath& path,
                                 const Demand& demand);

// The physical root of (14): the one that stays finite as sin(alpha) -> 0, written
// u = 2 C / (beta + sign(beta) sqrt(beta^2 - 4 a C)) so that no two large terms cancel.
// Throws TransformError when the discriminant is negative (no real thrust gives the demand).
double physical_thrust_root(const ThrustQuadratic& q);

// Eqs (11)-(14): the controls that make (x'', z'') = (v_x, v_z) at this state. Throws
// TransformError, carrying the state and the demand, when v <= 0 or no real root exists.
Controls transform_controls(const ScaledModel& model, const State& state, const Demand& demand);

// The same at a flight path already computed (flight_path of the state) and the pitch rate, for
// callers that reuse the path; transform_controls above is this after flight_path. Throws
// TransformError (without the state) when no real root exists.
Controls transform_controls(const ScaledModel& model, const FlightPath& path, double theta_dot,
                            const Demand& demand);
// The same for a state whose flight path is known; errors carry the state and the demand.
Controls transform_controls(const ScaledModel& model, const State& state, const FlightPath& path,
                            const Demand& demand);

}  // namespace ctol
