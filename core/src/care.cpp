// The public CARE and LQR entry points: input checks, then dispatch to the solver instantiated
// for the size (care_steps.hpp, one translation unit per size), and the non-template helpers
// the solver shares.
#include "ctol/care.hpp"

#include <cmath>
#include <complex>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>

#include "care_internal.hpp"
#include "ctol/errors.hpp"

namespace ctol {
namespace care_detail {

using Eigen::Index;

std::string str(std::complex<double> z) {
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g}{:+.6g}i", z.real(), z.imag());
}

void throw_on_axis(std::complex<double> lambda, double norm_h, double tol, const std::string& why) {
  throw DesignError(
      fmt::format("CARE: the Hamiltonian has eigenvalue {} on or numerically at the imaginary axis "
                  "(|Re| = {:.3g} <= {:.1e} * ||H||_F = {:.3g}); {}",
                  str(lambda), std::abs(lambda.real()), tol, tol * norm_h, why));
}

// Dynamic types: speed is moot on the failure path.
void fail(const Eigen::MatrixXd& H, const std::string& what) {
  const double norm_h = H.norm();
  Eigen::EigenSolver<Eigen::MatrixXd> es(H, false);
  if (es.info() == Eigen::Success) {
    const Eigen::VectorXcd& ev = es.eigenvalues();
    Index k = 0;
    ev.real().cwiseAbs().minCoeff(&k);
    if (std::abs(ev(k).real()) <= kAxisDiagnosisTol * norm_h) {
      throw_on_axis(ev(k), norm_h, kAxisDiagnosisTol, what);
    }
  }
  throw DesignError("CARE: " + what);
}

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

}  // namespace care_detail

namespace {

using care_detail::ConstMatrixRef;
using Eigen::Index;

std::string size_str(const ConstMatrixRef& X) {
  return fmt::format("{}x{}", X.rows(), X.cols());
}

void require_finite(const ConstMatrixRef& X, const char* name) {
  if (!X.allFinite()) throw InputError(fmt::format("CARE: {} has a NaN or infinite entry", name));
}

void require_symmetric(const ConstMatrixRef& X, const char* name) {
  const double asym = (X - X.transpose()).norm();
  const double scale = X.norm();
  if (asym > care_detail::kSymmetryTol * scale) {
    throw InputError(fmt::format("CARE: {} is not symmetric (||{} - {}'||_F / ||{}||_F = {:.3g})",
                                 name, name, name, name, asym / scale));
  }
}

// Sizes, finiteness and symmetry: cheap, done on the dynamic inputs before dispatch.
void validate_inputs(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                     const ConstMatrixRef& R) {
  if (A.rows() == 0 || A.rows() != A.cols()) {
    throw InputError(fmt::format("CARE: A must be square and non-empty, got {}", size_str(A)));
  }
  const Index n = A.rows();
  if (B.rows() != n) {
    throw InputError(
        fmt::format("CARE: B must have {} rows (A is {}x{}), got {}", n, n, n, size_str(B)));
  }
  if (B.cols() == 0) throw InputError(fmt::format("CARE: B has no columns ({})", size_str(B)));
  const Index m = B.cols();
  if (Q.rows() != n || Q.cols() != n) {
    throw InputError(
        fmt::format("CARE: Q must be {}x{} (the size of A), got {}", n, n, size_str(Q)));
  }
  if (R.rows() != m || R.cols() != m) {
    throw InputError(
        fmt::format("CARE: R must be {}x{} (B has {} columns), got {}", m, m, m, size_str(R)));
  }
  require_finite(A, "A");
  require_finite(B, "B");
  require_finite(Q, "Q");
  require_finite(R, "R");
  require_symmetric(Q, "Q");
  require_symmetric(R, "R");
}

// Fixed-size code for the sizes this project uses, dynamic for the rest.
LqrDesign dispatch(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                   const ConstMatrixRef& R) {
  validate_inputs(A, B, Q, R);
  if (B.cols() == 1) {
    if (A.rows() == 2) return care_detail::solve<2, 1>(A, B, Q, R);
    if (A.rows() == 4) return care_detail::solve<4, 1>(A, B, Q, R);
  }
  return care_detail::solve<Eigen::Dynamic, Eigen::Dynamic>(A, B, Q, R);
}

}  // namespace

CareSolution solve_care(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                        const ConstMatrixRef& R) {
  LqrDesign design = dispatch(A, B, Q, R);
  return CareSolution{std::move(design.P), design.care_relative_residual};
}

LqrDesign design_lqr(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                     const ConstMatrixRef& R) {
  return dispatch(A, B, Q, R);
}

}  // namespace ctol
