// The Newton step that refines the CARE's solution, on dynamic types for every size. A unit of
// its own, apart from the dynamic solver (care_dynamic.cpp) and the existence checks
// (care_checks.cpp): Eigen's complex Schur decomposition and the complex products around it are
// the heaviest part of the dynamic path to compile, and apart, each of the three units compiles
// in well under 1 GB.
#include "care_internal.hpp"

#include <complex>

#include <Eigen/Eigenvalues>

namespace ctol::care_detail {

using Eigen::Index;

// residual(P + X) = -X G X after this step. Bartels-Stewart on the complex Schur form of
// F = A - G P; dynamic types as it runs only on ill-conditioned problems.
Eigen::MatrixXd newton_correction(const Eigen::MatrixXd& F, const Eigen::MatrixXd& residual) {
  const Eigen::ComplexSchur<Eigen::MatrixXd> schur(F);
  const Eigen::MatrixXcd& U = schur.matrixU();
  const Eigen::MatrixXcd& T = schur.matrixT();
  // T^H Y + Y T = -U^H residual U, solved column by column (T upper triangular).
  Eigen::MatrixXcd Y = -(U.adjoint() * residual * U);
  const Index n = F.rows();
  for (Index j = 0; j < n; ++j) {
    for (Index i = 0; i < n; ++i) {
      std::complex<double> s = Y(i, j);
      for (Index k = 0; k < i; ++k) s -= std::conj(T(k, i)) * Y(k, j);
      for (Index k = 0; k < j; ++k) s -= Y(i, k) * T(k, j);
      Y(i, j) = s / (std::conj(T(i, i)) + T(j, j));  // nonzero: F is stable
    }
  }
  const Eigen::MatrixXd X = (U * Y * U.adjoint()).real();
  return 0.5 * (X + X.transpose());
}

}  // namespace ctol::care_detail
