// The CARE's existence checks, on dynamic types for every size: Q's factor and semidefiniteness,
// the PBH ranks of (A, B) and (A, Q^(1/2)), and R's diagnosis. A unit of their own, apart from
// the dynamic solver (care_dynamic.cpp) and the Newton step (care_newton.cpp): Eigen's
// column-pivoted QR (real and complex) and its symmetric eigensolver are a large part of the
// dynamic path's compile time and memory, and apart, each of the three units compiles in well
// under 1 GB.
#include "care_internal.hpp"

#include <complex>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/eigenvalues.hpp"

namespace ctol::care_detail {

using Eigen::Dynamic;
using Eigen::Index;
using cplx = std::complex<double>;

namespace {

using Eigen::MatrixXd;

// Numerical rank by column-pivoted QR; cheap and rank-revealing enough for a PBH test.
template <typename Mat>
Index numerical_rank(const Mat& M) {
  Eigen::ColPivHouseholderQR<Mat> qr(M);
  qr.setThreshold(kRankTol);
  return qr.rank();
}

// PBH ranks of [A - lambda I, Bn] and, if asked, [A - lambda I; Cn] (Bn, Cn already normalised).
template <typename Scalar>
void pbh_ranks(const MatrixXd& A, const MatrixXd& Bn, const MatrixXd& Cn, Scalar lambda,
               double inv_scale_a, bool test_obsv, Index& rank_ctrb, Index& rank_obsv) {
  const Index n = A.rows(), m = Bn.cols();
  using Square = Eigen::Matrix<Scalar, Dynamic, Dynamic>;
  Square shifted = A.template cast<Scalar>();
  shifted.diagonal().array() -= lambda;
  shifted *= inv_scale_a;
  Square ctrb(n, n + m);
  ctrb << shifted, Bn.template cast<Scalar>();
  rank_ctrb = numerical_rank(ctrb);
  rank_obsv = n;
  if (test_obsv) {
    Square obsv(2 * n, n);
    obsv << shifted, Cn.template cast<Scalar>();
    rank_obsv = numerical_rank(obsv);
  }
}

// A factor C with C'C = Q, and whether Q is clearly definite, in which case (A, Q^(1/2)) is
// observable and the detectability test can be skipped.
struct QFactor {
  MatrixXd C;
  bool definite = false;
};

// Q must be positive semidefinite; its square root C is what the detectability test needs.
// The common LQR case, a diagonal Q, needs no eigen-decomposition.
QFactor factor_q(const MatrixXd& Q) {
  const Index n = Q.rows();
  QFactor factor{MatrixXd(n, n)};
  Eigen::VectorXd eig(n);
  const bool diagonal = (Q.array() != 0.0).count() == (Q.diagonal().array() != 0.0).count();
  if (diagonal) {
    eig = Q.diagonal();
  } else {
    const Eigen::SelfAdjointEigenSolver<MatrixXd> es(Q);
    eig = es.eigenvalues();
    factor.C = es.eigenvectors().transpose();
  }
  const double smallest = eig.minCoeff();
  if (smallest < -kPsdTol * eig.cwiseAbs().maxCoeff()) {
    throw InputError(
        fmt::format("CARE: Q is not positive semidefinite (smallest eigenvalue {:.6g})", smallest));
  }
  const Eigen::VectorXd root = eig.cwiseMax(0.0).cwiseSqrt();
  // sigma_min(C) / ||C||_F far above kRankTol: the stacked PBH matrix has full rank anyway.
  factor.definite = root.minCoeff() > 1e4 * kRankTol * root.norm();
  if (diagonal) {
    factor.C = root.asDiagonal();
  } else {
    factor.C = root.asDiagonal() * factor.C;
  }
  return factor;
}

// The aircraft's size on fixed types, as design_lqr's hot path (the pitch loop) runs this check
// at every design; both instantiations are compiled once, in eigenvalues.cpp.
EigenvaluesX eigenvalues_of(const MatrixXd& A) {
  if (A.rows() != 4) return eigenvalues(A);
  const Eigenvalues4 fixed = eigenvalues(Eigen::Matrix4d(A));
  return EigenvaluesX{fixed.values, fixed.converged};
}

}  // namespace

void throw_r_not_positive_definite(const ConstMatrixRef& R) {
  const Eigen::SelfAdjointEigenSolver<MatrixXd> es(R, Eigen::EigenvaluesOnly);
  throw InputError(fmt::format("CARE: R is not positive definite (smallest eigenvalue {:.6g})",
                               es.eigenvalues()(0)));
}

void check_stabilisable_and_detectable(const ConstMatrixRef& A_in, const ConstMatrixRef& B_in,
                                       const ConstMatrixRef& Q_in) {
  const MatrixXd A = A_in, B = B_in;
  const QFactor q = factor_q(Q_in);
  const Index n = A.rows();
  const EigenvaluesX es = eigenvalues_of(A);
  if (!es.converged) throw DesignError("CARE: eigenvalues of A did not converge");
  const double norm_a = A.norm(), norm_b = B.norm(), norm_c = q.C.norm();
  const double inv_a = norm_a > 0.0 ? 1.0 / norm_a : 1.0;
  const MatrixXd Bn = B * (norm_b > 0.0 ? 1.0 / norm_b : 1.0);
  const MatrixXd Cn = q.C * (norm_c > 0.0 ? 1.0 / norm_c : 1.0);
  for (Index i = 0; i < n; ++i) {
    const cplx lambda = es.values(i);
    if (lambda.real() < -kMarginalTol * norm_a) continue;
    if (lambda.imag() < 0.0) continue;  // its conjugate gives the same ranks
    bool repeated = false;              // exact repeats (a Jordan block) need one test
    for (Index j = 0; j < i; ++j) repeated = repeated || es.values(j) == lambda;
    if (repeated) continue;
    Index rank_ctrb = 0, rank_obsv = 0;
    if (lambda.imag() == 0.0) {
      pbh_ranks(A, Bn, Cn, lambda.real(), inv_a, !q.definite, rank_ctrb, rank_obsv);
    } else {
      pbh_ranks(A, Bn, Cn, lambda, inv_a, !q.definite, rank_ctrb, rank_obsv);
    }
    if (rank_ctrb < n) {
      throw DesignError(fmt::format(
          "CARE: (A, B) is not stabilisable: eigenvalue {} of A (Re >= 0) is uncontrollable, "
          "rank [A - lambda I, B] = {} < {}",
          str(lambda), rank_ctrb, n));
    }
    if (rank_obsv < n) {
      throw DesignError(fmt::format(
          "CARE: (A, Q^(1/2)) is not detectable: eigenvalue {} of A (Re >= 0) is unobservable, "
          "rank [A - lambda I; Q^(1/2)] = {} < {}",
          str(lambda), rank_obsv, n));
    }
  }
}

}  // namespace ctol::care_detail
