// Continuous algebraic Riccati equation (paper eq 27) and LQR design on top of it.
//
// Method: determinant-scaled Newton iteration for the matrix sign of the Hamiltonian
// H = [[A, -B R^-1 B'], [-Q, -A']], then P from the least-squares system
// [W12; W22 + I] P = -[W11 + I; W21] with W = sign(H) (Gardiner & Laub 1986, Byers 1987).
// H is first balanced (P solved as alpha * P~ so that the G and Q blocks have equal norms), and
// Newton steps on the CARE polish P when the residual is above 1e-13 (ill-conditioned problems
// only). Sizes n = 2, 4 with one input run on fixed-size Eigen types, with no heap use besides
// the returned matrices; every other size runs the same code on dynamic types.
//
// The inputs are Eigen::Ref, so fixed-size callers (Matrix4d, Vector4d, ...) pass their storage
// without a heap copy (as Drake's LQR does).
//
// Errors: InputError for malformed data (sizes, non-finite entries, Q or R not symmetric, R not
// positive definite, Q not positive semidefinite); DesignError when no stabilising solution can
// be computed ((A, B) not stabilisable, (A, Q^{1/2}) not detectable, a Hamiltonian eigenvalue on
// or numerically at the imaginary axis, residual above kCareMaxRelativeResidual). Every message
// starts with "CARE:" and names the matrix, size or eigenvalue at fault.
#pragma once

#include <Eigen/Core>

namespace ctol {

// Above this relative residual the solution is rejected.
inline constexpr double kCareMaxRelativeResidual = 1e-8;

struct CareSolution {
  Eigen::MatrixXd P;  // symmetric positive semidefinite, stabilising
  // ||A'P + PA - P B R^-1 B' P + Q||_F / (||A'P||_F + ||PA||_F + ||P B R^-1 B' P||_F + ||Q||_F)
  double relative_residual = 0.0;
};

// Stabilising solution of A'P + PA - P B R^-1 B' P + Q = 0 (paper eq 27).
// A n x n, B n x m, Q n x n symmetric PSD, R m x m symmetric PD.
CareSolution solve_care(const Eigen::Ref<const Eigen::MatrixXd>& A,
                        const Eigen::Ref<const Eigen::MatrixXd>& B,
                        const Eigen::Ref<const Eigen::MatrixXd>& Q,
                        const Eigen::Ref<const Eigen::MatrixXd>& R);

struct LqrDesign {
  Eigen::MatrixXd K;  // m x n, K = R^-1 B' P, for the control law u = -K x
  Eigen::MatrixXd P;
  Eigen::VectorXcd closed_loop_eigenvalues;  // of A - B K
  double care_relative_residual = 0.0;
};

// K = R^-1 B' P, closed-loop eigenvalues of A - B K. Same checks and errors as solve_care.
LqrDesign design_lqr(const Eigen::Ref<const Eigen::MatrixXd>& A,
                     const Eigen::Ref<const Eigen::MatrixXd>& B,
                     const Eigen::Ref<const Eigen::MatrixXd>& Q,
                     const Eigen::Ref<const Eigen::MatrixXd>& R);

}  // namespace ctol
