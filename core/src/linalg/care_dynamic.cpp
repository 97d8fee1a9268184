// The CARE solver instantiated for every size but the aircraft's, on dynamic types, and its
// failure diagnosis, which every size shares. One size per translation unit (care_internal.hpp
// says why); the other helpers on dynamic types are in care_checks.cpp and care_newton.cpp.
#include "care_steps.hpp"

namespace ctol::care_detail {

void throw_on_axis(std::complex<double> lambda, double norm_h, double tol, const std::string& why) {
  throw DesignError(
      fmt::format("CARE: the Hamiltonian has eigenvalue {} on or numerically at the imaginary axis "
                  "(|Re| = {:.3g} <= {:.1e} * ||H||_F = {:.3g}); {}",
                  str(lambda), std::abs(lambda.real()), tol, tol * norm_h, why));
}

// Dynamic types: speed is moot on the failure path.
void fail(const Eigen::MatrixXd& H, const std::string& what) {
  const double norm_h = H.norm();
  const EigenvaluesX es = eigenvalues(H);
  if (es.converged) {
    const Eigen::VectorXcd& ev = es.values;
    Index k = 0;
    ev.real().cwiseAbs().minCoeff(&k);
    if (std::abs(ev(k).real()) <= kAxisDiagnosisTol * norm_h) {
      throw_on_axis(ev(k), norm_h, kAxisDiagnosisTol, what);
    }
  }
  throw DesignError("CARE: " + what);
}

template LqrDesign solve<Eigen::Dynamic, Eigen::Dynamic>(const ConstMatrixRef& A,
                                                         const ConstMatrixRef& B,
                                                         const ConstMatrixRef& Q,
                                                         const ConstMatrixRef& R);

}  // namespace ctol::care_detail
