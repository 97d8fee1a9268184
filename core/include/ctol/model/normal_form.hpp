// The error-coordinates normal form and its linearisation at level trim: the nominal
// nonminimum phase system (24) and the zero dynamics (18).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "ctol/model/trim.hpp"

namespace ctol {

// Eq (24) at level trim: state (e_z, e_z', theta - theta*, theta'), scaled (e_z = Z/g - z_c), input
// v_z tilde (in g). With x' = x_c' = v* and e_x = 0 the only nonzero row besides the two
// integrators is the pitch row: A = [[0,1,0,0],[0,0,0,0],[0,0,0,1],[0,a42,a43,a44]],
// B = (0, 1, 0, b4), b4 close to 1/eps (the printed B = (0,1,0,1) is a slip for this).
struct NominalSystem {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  Eigen::Vector4d B = Eigen::Vector4d::Zero();
  TrimPoint trim;
};

// Analytic Jacobians of eq (13) with (14) at trim (derivation in normal_form.cpp);
// tests/test_normal_form.cpp checks them against central differences of the full transform.
// With printed slips (model.slips): the Jacobians of the slipped transform by differences
// (nominal_system_by_differences) when (13) or (14) is slipped; then a42_sign flips A(3,1) and
// b_24 sets B = (0, 1, 0, 1), the printed (24). Without slips, the analytic Jacobians.
NominalSystem nominal_system(const ScaledModel& model, double airspeed_mps);

// Eq (24) from five-point central differences of transform_controls at trim (steps 1e-4 in
// theta, theta', z'/v and v_z): for any transform, slipped or derived; agrees with the analytic
// Jacobians of a derived model to about 1e-9 (tests/test_normal_form.cpp).
NominalSystem nominal_system_by_differences(const ScaledModel& model, double airspeed_mps);

// Eigenvalues of the zero dynamics of the nominal system: theta~'' = a43 theta~ + a44 theta~'.
// A saddle (one negative, one positive) for a nonminimum phase aircraft. Ordered ascending.
Eigen::Vector2d zero_dynamics_eigenvalues(const NominalSystem& nominal);

// The paper's closed form of eq (18), linearised at theta = 0 instead of at trim:
// (1/eps) [(1 + K1) K3 / v*^2 + (a_d - a_l c) v*^2], in 1/s^2.
double zero_dynamics_coefficient_eq18(const ScaledModel& model, double airspeed_mps);

// {"A": 4x4 rows, "B": [4], "zero_dynamics_eigenvalues": [2], "trim_theta_rad": ...}
nlohmann::json to_json(const NominalSystem& nominal);

}  // namespace ctol
