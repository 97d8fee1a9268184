// The one instantiation of Eigen::EigenSolver for 4x4 matrices in the suite
// (ctol/linalg/eigenvalues.hpp says why); the dynamic size has its own unit,
// eigenvalues_dynamic.cpp, so that neither needs the memory of both.
#include "ctol/linalg/eigenvalues.hpp"

#include <Eigen/Eigenvalues>

namespace ctol {

Eigenvalues4 eigenvalues(const Eigen::Matrix4d& M) {
  const Eigen::EigenSolver<Eigen::Matrix4d> es(M, false);
  return Eigenvalues4{es.eigenvalues(), es.info() == Eigen::Success};
}

}  // namespace ctol
