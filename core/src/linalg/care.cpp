// The public CARE and LQR entry points: input checks, then dispatch to the solver instantiated
// for the size (care_steps.hpp, one translation unit per size).
#include "ctol/linalg/care.hpp"

#include <cmath>
#include <complex>
#include <string>
#include <utility>

#include <fmt/format.h>

#include "care_internal.hpp"
#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace care_detail {

std::string str(std::complex<double> z) {
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g}{:+.6g}i", z.real(), z.imag());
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

// Fixed-size code for the aircraft's pitch loop (4 states, 1 input), dynamic for the rest: every
// further fixed size would compile Eigen's decompositions once more (care_internal.hpp).
LqrDesign dispatch(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                   const ConstMatrixRef& R) {
  validate_inputs(A, B, Q, R);
  if (B.cols() == 1 && A.rows() == 4) return care_detail::solve<4, 1>(A, B, Q, R);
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
