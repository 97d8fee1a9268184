// Private to the CARE solver (not installed): the steps of the matrix-sign CARE method as
// templates on the sizes, included only by the translation units that instantiate one size each
// (care_fixed4.cpp, care_dynamic.cpp).
#pragma once

#include <cmath>
#include <complex>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Cholesky>

#include "care_internal.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/eigenvalues.hpp"

namespace ctol::care_detail {

using Eigen::Dynamic;
using Eigen::Index;
using cplx = std::complex<double>;

constexpr int twice(int n) {
  return n == Dynamic ? Dynamic : 2 * n;
}
constexpr int sum(int a, int b) {
  return a == Dynamic || b == Dynamic ? Dynamic : a + b;
}

// Operator 1-norm (max column sum): cheap, and what the sign-iteration stopping test uses.
template <typename Mat>
double one_norm(const Mat& X) {
  return X.cwiseAbs().colwise().sum().maxCoeff();
}

// In-place inverse by Gauss-Jordan elimination with partial pivoting, also giving the pivot
// moduli (|det| is their product). At 8x8 this is several times faster than Eigen's
// PartialPivLU + inverse(), whose triangular solves are tuned for large matrices.
// Returns false on an exactly zero pivot.
template <typename Mat, typename Vec>
bool invert_in_place(Mat& Z, Vec& pivots) {
  using IndexVec = Eigen::Matrix<Index, Mat::RowsAtCompileTime, 1, 0, Mat::MaxRowsAtCompileTime, 1>;
  const Index k = Z.rows();
  IndexVec row_of(k);
  Vec f(k);
  for (Index j = 0; j < k; ++j) {
    Index p = 0;
    Z.col(j).tail(k - j).cwiseAbs().maxCoeff(&p);
    p += j;
    const double pivot = Z(p, j);
    if (pivot == 0.0) return false;
    row_of(j) = p;
    if (p != j) Z.row(p).swap(Z.row(j));
    pivots(j) = std::abs(pivot);
    f.head(k) = Z.col(j);  // a block write: no resize code, which trips GCC 12 warnings
    f(j) = 0.0;
    Z.col(j).setZero();
    Z(j, j) = 1.0;
    Z.row(j) *= 1.0 / pivot;
    Z.noalias() -= f * Z.row(j);  // row j is untouched as f(j) = 0
  }
  // Row swaps of the input are column swaps of its inverse, undone in reverse order.
  for (Index j = k - 1; j >= 0; --j) {
    if (row_of(j) != j) Z.col(j).swap(Z.col(row_of(j)));
  }
  return true;
}

// Restores the Hamiltonian structure (Z22 = -Z11', Z12 and Z21 symmetric) lost to rounding, so
// that sign(H) stays Hamiltonian and P comes out nearly symmetric.
template <typename Mat>
void restore_hamiltonian(Mat& Z, Index n) {
  for (Index j = 0; j < n; ++j) {
    for (Index i = 0; i < n; ++i) {
      const double z11 = 0.5 * (Z(i, j) - Z(n + j, n + i));
      Z(i, j) = z11;
      Z(n + j, n + i) = -z11;
    }
    for (Index i = 0; i < j; ++i) {
      const double z12 = 0.5 * (Z(i, n + j) + Z(j, n + i));
      Z(i, n + j) = Z(j, n + i) = z12;
      const double z21 = 0.5 * (Z(n + i, j) + Z(n + j, i));
      Z(n + i, j) = Z(n + j, i) = z21;
    }
  }
}

// Householder QR of the tall M (k x n), unblocked: M's strict upper triangle becomes R's, r_diag
// gets R's diagonal and Y is overwritten by Q'Y. Eigen's blocked QR costs several times more at
// 8x4. A zero column leaves r_diag(j) = 0 for the caller's rank test.
template <typename MatM, typename MatY, typename Vec>
void householder_qr_in_place(MatM& M, MatY& Y, Vec& r_diag) {
  const Index k = M.rows(), n = M.cols();
  for (Index j = 0; j < n; ++j) {
    auto v = M.col(j).tail(k - j);
    const double norm = v.norm();
    r_diag(j) = 0.0;
    if (norm == 0.0) continue;
    const double alpha = v(0) > 0.0 ? -norm : norm;  // sign against cancellation in v(0) - alpha
    v(0) -= alpha;
    const double beta = 2.0 / v.squaredNorm();  // reflector I - beta v v'
    for (Index c = j + 1; c < n; ++c) {
      auto col = M.col(c).tail(k - j);
      col -= (beta * v.dot(col)) * v;
    }
    for (Index c = 0; c < Y.cols(); ++c) {
      auto col = Y.col(c).tail(k - j);
      col -= (beta * v.dot(col)) * v;
    }
    r_diag(j) = alpha;
  }
}

// Solves R X = Y(0:n, :) in place, R from householder_qr_in_place.
template <typename MatM, typename Vec, typename MatY>
void back_substitute(const MatM& M, const Vec& r_diag, MatY& Y) {
  for (Index j = M.cols() - 1; j >= 0; --j) {
    Y.row(j) /= r_diag(j);
    for (Index i = 0; i < j; ++i) Y.row(i) -= M(i, j) * Y.row(j);
  }
}

// The steps of solve(), one per phase of the method, on the types of one size: fixed for the
// sizes this project uses, so that the hot path (the 4x4 pitch loop) never touches the heap.
template <int N, int M>
struct CareSteps {
  using MatN = Eigen::Matrix<double, N, N>;
  using MatNM = Eigen::Matrix<double, N, M>;
  using MatMN = Eigen::Matrix<double, M, N>;
  using MatM = Eigen::Matrix<double, M, M>;
  using Mat2N = Eigen::Matrix<double, twice(N), twice(N)>;
  using Mat2NxN = Eigen::Matrix<double, twice(N), N>;
  using VecN = Eigen::Matrix<double, N, 1>;

  // The balanced Hamiltonian: H = [[A, -alpha G], [-Q / alpha, -A']] stands for P / alpha.
  struct Hamiltonian {
    Mat2N H;
    double alpha = 1.0;
  };

  // P with its gain K = R^-1 B'P, the CARE residual matrix and its relative size.
  struct Candidate {
    MatN P;
    MatMN K;
    MatN residual;
    double relative_residual = 0.0;
  };

  // R must be positive definite: its Cholesky factor gives R^-1 B' in every later step, and a
  // failure here is a malformed input, reported with R's smallest eigenvalue.
  static Eigen::LLT<MatM> factor_r(const MatM& R, const ConstMatrixRef& R_in) {
    Eigen::LLT<MatM> llt(R);
    if (llt.info() != Eigen::Success) throw_r_not_positive_definite(R_in);
    return llt;
  }

  // Solving for P / alpha with alpha = sqrt(||Q|| / ||G||) gives G and Q equal norms in H. H stays
  // similar (diag(I, I / alpha)), but the sign iteration gets far more accurate on models where
  // G = B R^-1 B' and Q differ by orders of magnitude.
  static Hamiltonian balanced_hamiltonian(const MatN& A, const MatN& G, const MatN& Q) {
    const Index n = A.rows();
    const double norm_g = G.norm(), norm_q = Q.norm();
    Hamiltonian h{Mat2N(2 * n, 2 * n)};
    h.alpha = norm_g > 0.0 && norm_q > 0.0 ? std::sqrt(norm_q / norm_g) : 1.0;
    h.H << A, -h.alpha * G, -Q / h.alpha, -A.transpose();
    return h;
  }

  // sign(H) by the determinant-scaled Newton iteration Z <- (c Z^-1 + Z / c) / 2: its invariant
  // subspaces are H's, and it needs only inverses, which are cheap and accurate at these sizes.
  static Mat2N matrix_sign(const Mat2N& H, Index n) {
    Mat2N Z = H, Z_next(2 * n, 2 * n);
    Eigen::Matrix<double, twice(N), 1> pivots(2 * n);
    double change = std::numeric_limits<double>::infinity(), previous_change = change;
    bool converged = false;
    for (int k = 0; k < kMaxSignIterations && !converged; ++k) {
      Z_next = Z;
      if (!invert_in_place(Z_next, pivots)) fail(H, "the sign iteration met a singular matrix");
      const bool scaled = change > kScalingOffTol;
      double c = 1.0;
      if (scaled) {
        // c = |det Z|^(1/2n) balances the eigenvalue moduli around 1 (Byers' scaling).
        double det = pivots.prod();
        if (!std::isnormal(det)) det = std::exp(pivots.array().log().sum());
        c = std::pow(det, 0.5 / static_cast<double>(n));
      }
      const double norm_inv = one_norm(Z_next);
      Z_next *= 0.5 * c;
      Z_next.noalias() += (0.5 / c) * Z;
      restore_hamiltonian(Z_next, n);
      if (!Z_next.allFinite()) fail(H, "the sign iteration diverged");
      const double norm_next = one_norm(Z_next);
      previous_change = change;
      change = one_norm(Z_next - Z) / norm_next;
      Z.swap(Z_next);
      if (!scaled) {
        // Higham's test: the next Newton step would change Z by less than kSignEta (relative),
        // so Z is already sign(H) to working precision. Or the change stalled at rounding level.
        converged = change <= std::sqrt(kSignEta / (norm_next * norm_inv)) ||
                    (change < kSignStallTol && change >= previous_change);
      }
    }
    if (!converged) {
      fail(H, fmt::format("the matrix sign iteration did not converge in {} steps (last relative "
                          "change {:.3g})",
                          kMaxSignIterations, change));
    }
    return Z;
  }

  // (sign(H) + I) annihilates the stable subspace [I; P / alpha], so P solves the least-squares
  // system [W12; W22 + I] P = -[W11 + I; W21]: by QR, as the system is tall and may be ill-posed.
  // Symmetrised, as P is in exact arithmetic.
  static MatN stable_subspace_solution(const Mat2N& Z, const Hamiltonian& h, Index n) {
    Mat2NxN lhs(2 * n, n), rhs(2 * n, n);
    lhs << Z.topRightCorner(n, n), Z.bottomRightCorner(n, n) + MatN::Identity(n, n);
    rhs << -Z.topLeftCorner(n, n) - MatN::Identity(n, n), -Z.bottomLeftCorner(n, n);
    VecN r_diag(n);
    householder_qr_in_place(lhs, rhs, r_diag);
    if (!(r_diag.cwiseAbs().minCoeff() > kGraphTol * r_diag.cwiseAbs().maxCoeff())) {
      fail(h.H,
           "the stable invariant subspace of the Hamiltonian is not the graph [I; P] of a "
           "matrix P");
    }
    back_substitute(lhs, r_diag, rhs);
    return (0.5 * h.alpha) * (rhs.topRows(n) + rhs.topRows(n).transpose());
  }

  // Gain and relative residual of A'P + PA - P G P + Q = 0 (||A'P||_F = ||PA||_F), with
  // P G P = (B'P)' K, which keeps the cancellation of a large P out of the residual.
  static Candidate evaluate(const MatN& A, const MatNM& B, const MatN& Q,
                            const Eigen::LLT<MatM>& llt, const MatN& P) {
    const Index n = A.rows(), m = B.cols();
    Candidate c{P, MatMN(m, n), MatN(n, n)};
    const MatMN BtP = B.transpose() * c.P;
    c.K = llt.solve(BtP);
    const MatN PA = c.P * A;
    const MatN PGP = BtP.transpose() * c.K;
    c.residual = PA.transpose() + PA - PGP + Q;
    const double denom = 2.0 * PA.norm() + PGP.norm() + Q.norm();
    c.relative_residual = denom > 0.0 ? c.residual.norm() / denom : 0.0;
    return c;
  }

  // Newton steps on the CARE where the sign iteration lost digits (a closed loop slow against
  // ||H||); never on well-conditioned problems such as the aircraft's. A step is kept only if it
  // lowers the residual, so refinement can never make the answer worse.
  static Candidate refine(const MatN& A, const MatNM& B, const MatN& Q, const Eigen::LLT<MatM>& llt,
                          Candidate best) {
    for (int step = 0; step < kMaxRefinements && best.relative_residual > kRefineAbove; ++step) {
      const MatN P_try = best.P + MatN(newton_correction(A - B * best.K, best.residual));
      Candidate trial = evaluate(A, B, Q, llt, P_try);
      if (!(trial.relative_residual < best.relative_residual)) break;
      best = std::move(trial);
    }
    return best;
  }

  // The answer is accepted only if it is stabilising (eig(A - B K) are the stable eigenvalues of
  // H, none on the axis) and the residual is small: the sign iteration can converge to noise.
  static Eigen::VectorXcd checked_closed_loop_eigenvalues(const MatN& A, const MatNM& B,
                                                          const Candidate& c, const Mat2N& H) {
    const Index n = A.rows();
    const auto ces = eigenvalues(MatN(A - B * c.K));
    if (!ces.converged) fail(H, "eigenvalues of A - B K did not converge");
    const double norm_h = H.norm();
    for (Index i = 0; i < n; ++i) {
      const cplx lambda = ces.values(i);
      if (std::abs(lambda.real()) <= kAxisTol * norm_h) {
        throw_on_axis(lambda, norm_h, kAxisTol, "no stabilising solution");
      }
      if (lambda.real() > 0.0) {
        fail(H, fmt::format("the computed P is not stabilising (eigenvalue {} of A - B K)",
                            str(lambda)));
      }
    }
    if (!(c.relative_residual <= kCareMaxRelativeResidual)) {
      fail(H, fmt::format("relative residual {:.3g} exceeds {:.0e}", c.relative_residual,
                          kCareMaxRelativeResidual));
    }
    return ces.values;
  }
};

template <int N, int M>
LqrDesign solve(const ConstMatrixRef& A_in, const ConstMatrixRef& B_in, const ConstMatrixRef& Q_in,
                const ConstMatrixRef& R_in) {
  using Steps = CareSteps<N, M>;
  const Index n = A_in.rows();
  const typename Steps::MatN A = A_in;
  const typename Steps::MatNM B = B_in;
  const typename Steps::MatN Q = 0.5 * (Q_in + Q_in.transpose());  // exactly symmetric from here on
  const typename Steps::MatM R = 0.5 * (R_in + R_in.transpose());

  const Eigen::LLT<typename Steps::MatM> llt = Steps::factor_r(R, R_in);
  check_stabilisable_and_detectable(A, B, Q);
  const typename Steps::MatN G = B * llt.solve(B.transpose());  // B R^-1 B'
  const typename Steps::Hamiltonian h = Steps::balanced_hamiltonian(A, G, Q);
  const typename Steps::Mat2N sign = Steps::matrix_sign(h.H, n);
  const typename Steps::MatN P = Steps::stable_subspace_solution(sign, h, n);
  const typename Steps::Candidate best =
      Steps::refine(A, B, Q, llt, Steps::evaluate(A, B, Q, llt, P));
  Eigen::VectorXcd eigenvalues = Steps::checked_closed_loop_eigenvalues(A, B, best, h.H);
  return LqrDesign{best.K, best.P, std::move(eigenvalues), best.relative_residual};
}

}  // namespace ctol::care_detail
