// Which nominal system (24) do the printed gains come from? The inverse of the LQR design:
// the pitch row (a42, a43, a44) whose LQR gains with the paper's Q, R and a given b4 match k.
#pragma once

#include <Eigen/Core>

#include "ctol/control/tracking_controller.hpp"

namespace ctol {

struct PitchRowFit {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();  // (a42, a43, a44)
  double b4 = 0.0;
  Eigen::Vector4d k = Eigen::Vector4d::Zero();  // LQR gains of the fitted system
  double max_gain_difference = 0.0;             // max |k - k_target|
  int iterations = 0;
};

// The nominal A of eq (24) with the given pitch row.
Eigen::Matrix4d nominal_a(const Eigen::Vector3d& pitch_row);

// Levenberg-Marquardt on k(a) - k_target (central-difference Jacobian through solve_care), from
// `start`. Throws DesignError when it does not converge, i.e. when max |k - k_target| at its end
// is above `tolerance` (default 1e-4: the printed gains carry four decimals, +-5e-5 each).
PitchRowFit fit_pitch_row_to_gains(const Eigen::Vector4d& k_target, double b4,
                                   const Eigen::Vector3d& start, const LqrWeights& weights = {},
                                   double tolerance = 1e-4);

}  // namespace ctol
