#include "ctol/control/gain_fit.hpp"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/care.hpp"

namespace ctol {

Eigen::Matrix4d nominal_a(const Eigen::Vector3d& row) {
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 1) = 1.0;
  A(2, 3) = 1.0;
  A(3, 1) = row[0];
  A(3, 2) = row[1];
  A(3, 3) = row[2];
  return A;
}

PitchRowFit fit_pitch_row_to_gains(const Eigen::Vector4d& k_target, double b4,
                                   const Eigen::Vector3d& start, const LqrWeights& weights,
                                   double tolerance) {
  if (!(tolerance > 0.0)) {
    throw InputError(fmt::format("gain fit: tolerance {} must be positive", tolerance));
  }
  const Eigen::Vector4d B(0.0, 1.0, 0.0, b4);
  const Eigen::Matrix<double, 1, 1> R(weights.R);
  auto gains = [&](const Eigen::Vector3d& a) -> Eigen::Vector4d {
    return design_lqr(nominal_a(a), B, weights.Q, R).K.row(0).transpose();
  };
  PitchRowFit fit;
  fit.b4 = b4;
  Eigen::Vector3d a = start;
  Eigen::Vector4d residual = gains(a) - k_target;
  double damping = 1e-3;
  for (int iteration = 1; iteration <= 200; ++iteration) {
    Eigen::Matrix<double, 4, 3> J;
    for (int j = 0; j < 3; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(a[j]));
      Eigen::Vector3d plus = a, minus = a;
      plus[j] += h;
      minus[j] -= h;
      J.col(j) = (gains(plus) - gains(minus)) / (2.0 * h);
    }
    const Eigen::Matrix3d normal = J.transpose() * J;
    const Eigen::Vector3d gradient = J.transpose() * residual;
    Eigen::Matrix3d damped = normal;
    damped.diagonal() += damping * normal.diagonal();
    const Eigen::Vector3d step = -damped.ldlt().solve(gradient);
    const Eigen::Vector3d trial = a + step;
    Eigen::Vector4d trial_residual;
    bool ok = true;
    try {
      trial_residual = gains(trial) - k_target;
    } catch (const DesignError&) {
      ok = false;  // a step into a non-stabilisable system: shorten it
    }
    if (ok && trial_residual.squaredNorm() < residual.squaredNorm()) {
      a = trial;
      residual = trial_residual;
      damping = std::max(damping / 3.0, 1e-12);
    } else {
      damping *= 4.0;
    }
    fit.iterations = iteration;
    if (step.norm() < 1e-12 * std::max(1.0, a.norm()) || residual.cwiseAbs().maxCoeff() < 1e-13) {
      break;
    }
    if (damping > 1e12) break;
  }
  fit.a = a;
  fit.k = gains(a);
  fit.max_gain_difference = (fit.k - k_target).cwiseAbs().maxCoeff();
  if (!std::isfinite(fit.max_gain_difference)) {
    throw DesignError("gain fit: Levenberg-Marquardt ended on a non-finite residual");
  }
  // A least-squares minimum that does not reproduce the target is no answer to "which system do
  // these gains come from": four gains, three unknowns, so an unreachable target ends here.
  if (!(fit.max_gain_difference <= tolerance)) {
    throw DesignError(fmt::format(
        "gain fit: did not converge: after {} iterations max |k - target| = {:.3g} > tolerance "
        "{:g} (k = [{:.6g}], target [{:.6g}], pitch row ({:.6g}))",
        fit.iterations, fit.max_gain_difference, tolerance,
        fmt::join(fit.k.data(), fit.k.data() + 4, ", "),
        fmt::join(k_target.data(), k_target.data() + 4, ", "),
        fmt::join(fit.a.data(), fit.a.data() + 3, ", ")));
  }
  return fit;
}

}  // namespace ctol
