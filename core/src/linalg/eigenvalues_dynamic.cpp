// The one instantiation of Eigen::EigenSolver for dynamic sizes in the suite
// (ctol/linalg/eigenvalues.hpp says why); the 4x4 one is in eigenvalues.cpp.
#include <Eigen/Eigenvalues>

#include "ctol/linalg/eigenvalues.hpp"

namespace ctol {

EigenvaluesX eigenvalues(const Eigen::MatrixXd& M) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  return EigenvaluesX{es.eigenvalues(), es.info() == Eigen::Success};
}

}  // namespace ctol
