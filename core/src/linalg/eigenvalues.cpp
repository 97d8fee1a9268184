// The one instantiation of Eigen::EigenSolver for 4x4 and for dynamic sizes in the suite
// (ctol/eigenvalues.hpp says why).
#include "ctol/eigenvalues.hpp"

#include <Eigen/Eigenvalues>

namespace ctol {

Eigenvalues4 eigenvalues(const Eigen::Matrix4d& M) {
  const Eigen::EigenSolver<Eigen::Matrix4d> es(M, false);
  return Eigenvalues4{es.eigenvalues(), es.info() == Eigen::Success};
}

EigenvaluesX eigenvalues(const Eigen::MatrixXd& M) {
  const Eigen::EigenSolver<Eigen::MatrixXd> es(M, false);
  return EigenvaluesX{es.eigenvalues(), es.info() == Eigen::Success};
}

}  // namespace ctol
