// Eigenvalues of general real matrices, by Eigen::EigenSolver (no eigenvectors, in its order),
// compiled once in the core (core/src/linalg/eigenvalues.cpp for 4x4, eigenvalues_dynamic.cpp
// for dynamic sizes). Eigen's eigensolvers are among its slowest templates to compile (seconds
// and hundreds of MB per instantiation), so a unit that needs eigenvalues calls these rather than
// instantiating its own; the values are bit for bit those of EigenSolver on the same matrix type.
#pragma once

#include <Eigen/Core>

namespace ctol {

// `converged` is false when Eigen's QR iteration did not converge; `values` then mean nothing.
struct Eigenvalues4 {
  Eigen::Vector4cd values;
  bool converged = false;
};
struct EigenvaluesX {
  Eigen::VectorXcd values;
  bool converged = false;
};

Eigenvalues4 eigenvalues(const Eigen::Matrix4d& M);
EigenvaluesX eigenvalues(const Eigen::MatrixXd& M);

}  // namespace ctol
