// Private to the CARE solver (not installed): what its translation units share. care.cpp holds the
// public functions and the input checks, and dispatches to the solver instantiated for the size
// (care_fixed4.cpp, care_dynamic.cpp; the steps are in care_steps.hpp). Each size is its own
// translation unit because every fixed size instantiates Eigen's decompositions afresh; only the
// aircraft's size (4, 1) has one, every other size runs on dynamic types.
#pragma once

#include <complex>
#include <string>

#include <Eigen/Core>

#include "ctol/linalg/care.hpp"

namespace ctol::care_detail {

using ConstMatrixRef = Eigen::Ref<const Eigen::MatrixXd>;

// Tolerances. All relative, so the checks do not depend on the units of the model.
inline constexpr double kSymmetryTol = 1e-10;  // ||X - X'||_F / ||X||_F
inline constexpr double kPsdTol =
    1e-12;  // smallest eigenvalue of Q against the largest |eigenvalue|
// Eigenvalues of A with Re >= -kMarginalTol * ||A||_F get the PBH tests. Loose (~sqrt(eps)) as a
// defective eigenvalue (the double integrator's) is only computed to about sqrt(eps).
inline constexpr double kMarginalTol = 1e-8;
// PBH rank threshold (pivot ratio of a column-pivoted QR), on [A - lambda I, B] with each block
// divided by its norm so that scaling A, B or Q does not change the verdict.
inline constexpr double kRankTol = 1e-10;
// A Hamiltonian eigenvalue with |Re| <= kAxisTol * ||H||_F counts as on the imaginary axis: the
// sign function's condition grows like 1/|Re|, so beyond this P would be noise anyway.
inline constexpr double kAxisTol = 1e-10;
// After a failure, a Hamiltonian eigenvalue this near the axis is named as the cause. Looser, as
// stable and unstable eigenvalues nearly coalesce there and are computed only to ~sqrt(eps).
inline constexpr double kAxisDiagnosisTol = 1e-6;
// Rank threshold of [W12; W22 + I] in the least squares for P. Only rounding level: a nearly
// singular matrix still gives a valid, if huge, P, which the residual check then vets.
inline constexpr double kGraphTol = 1e-13;
inline constexpr int kMaxSignIterations = 100;
// Newton steps on the CARE are taken while the relative residual is above kRefineAbove.
inline constexpr double kRefineAbove = 1e-13;
inline constexpr int kMaxRefinements = 3;
// Relative accuracy asked of sign(H) (Higham's stopping test); and below kSignStallTol, a change
// that stops decreasing is taken as rounding level.
inline constexpr double kSignEta = 1e-14;
inline constexpr double kSignStallTol = 1e-6;
// Above this relative change, determinant scaling is used; below, plain Newton converges fastest.
inline constexpr double kScalingOffTol = 1e-2;

// The whole design on fixed-size types for (N, M) = (4, 1), dynamic for
// (Eigen::Dynamic, Eigen::Dynamic). Inputs already checked by validate_inputs (care.cpp).
template <int N, int M>
LqrDesign solve(const ConstMatrixRef& A, const ConstMatrixRef& B, const ConstMatrixRef& Q,
                const ConstMatrixRef& R);

// "1.5" or "1.5+2i": eigenvalues in messages.
std::string str(std::complex<double> z);

// The rest runs on dynamic types whatever the size, each part in the unit that compiles its
// Eigen decompositions: the existence checks in care_checks.cpp, the failure path in
// care_dynamic.cpp, the Newton step in care_newton.cpp.

// InputError naming R's smallest eigenvalue (R failed its Cholesky factorisation).
[[noreturn]] void throw_r_not_positive_definite(const ConstMatrixRef& R);

// Q must be positive semidefinite (InputError), (A, B) stabilisable and (A, Q^(1/2)) detectable
// (DesignError naming the eigenvalue of A at fault): PBH tests on the eigenvalues of A that are
// not clearly stable, so that such a problem gets an error naming the eigenvalue rather than a
// sign iteration that fails later. Only verdicts come out, so the fixed sizes run it on dynamic
// types too, and Eigen's QR and symmetric eigensolver are compiled once, in care_checks.cpp.
void check_stabilisable_and_detectable(const ConstMatrixRef& A, const ConstMatrixRef& B,
                                       const ConstMatrixRef& Q);

// DesignError: a Hamiltonian eigenvalue on or numerically at the imaginary axis.
[[noreturn]] void throw_on_axis(std::complex<double> lambda, double norm_h, double tol,
                                const std::string& why);

// Failure path of the solver: blames the Hamiltonian eigenvalue nearest the imaginary axis when
// it is close enough to be the likely cause, else reports `what`.
[[noreturn]] void fail(const Eigen::MatrixXd& H, const std::string& what);

// Newton step X for the CARE at P: (A - G P)' X + X (A - G P) = -residual(P).
Eigen::MatrixXd newton_correction(const Eigen::MatrixXd& F, const Eigen::MatrixXd& residual);

}  // namespace ctol::care_detail
