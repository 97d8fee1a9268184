// The DOP853 driver of integrate_ode: the explicit Runge-Kutta method of Dormand and Prince of
// order 8 (dop853_tableau.hpp) on the explicit driver (explicit_runge_kutta.hpp), with Hairer's
// error estimate of dop853.f and the method's 7th-order dense output.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <utility>

#include "dop853_tableau.hpp"
#include "explicit_runge_kutta.hpp"
#include "ode_integrator_internal.hpp"
#include "runge_kutta_stages.hpp"

namespace ctol::ode_internal {
namespace {

// The 7th-order interpolant of the last step, from three extra stages.
template <class Stages>
class Dop853DenseOutput {
 public:
  using Vector = typename Stages::Vector;
  using Tableau = Dop853Tableau;

  Dop853DenseOutput(const OdeOptions&, Eigen::Index size) {
    for (Vector& f : dense_) f.setZero(size);
  }

  void start_segment() {}
  void step_accepted(const Stages&, double) {}

  // The three extra stages and the coefficients of the interpolant.
  template <class Evaluate>
  void prepare(Stages& step, double h, Evaluate&& evaluate) {
    step.template compute_stage_range<Tableau::stages + 1, Tableau::all_stages>(h, evaluate);
    dense_[0] = step.y_new - step.y;
    dense_[1] = h * step.k[0] - dense_[0];
    dense_[2] = 2.0 * dense_[0] - h * (step.k[Tableau::stages] + step.k[0]);
    const Vector zero = Vector::Zero(step.size());
    [&]<int... i>(std::integer_sequence<int, i...>) {
      (step.template weighted_sum<Tableau::all_stages>(
           zero, h, [](int j) { return Tableau::d[i][j]; }, dense_[3 + i]),
       ...);
    }
    (std::make_integer_sequence<int, 4>{});
  }

  // y at t + x h, 0 < x < 1.
  void interpolate(const Stages& step, double x, Vector& y) const {
    y = dense_[6];
    for (int i = 5; i >= 0; --i) {
      // y = x (F0 + (1-x) (F1 + x (F2 + (1-x) (F3 + x (F4 + (1-x) (F5 + x F6)))))), inside out.
      y *= (i % 2 == 1) ? x : 1.0 - x;
      y += dense_[i];
    }
    y = step.y + x * y;
  }

 private:
  std::array<Vector, 7> dense_;  // coefficients of the interpolant
};

// Hairer's combination of the 5th- and 3rd-order estimates, in the weighted RMS norm, with the
// step control of dop853.f (error^(-1/8), no integral term).
struct Dop853ErrorEstimate {
  static constexpr double pi_beta = 0.0;

  template <class Stages, class Vector = typename Stages::Vector>
  static double norm(const Stages& step, double h, const Vector& scale) {
    const Vector zero = Vector::Zero(step.size());
    Vector err5, err3;  // the weights carry no h: (1.0 e_j) k_j is e_j k_j
    step.template weighted_sum<Dop853Tableau::stages>(
        zero, 1.0, [](int j) { return Dop853Tableau::e5[j]; }, err5);
    step.template weighted_sum<Dop853Tableau::stages>(
        zero, 1.0, [](int j) { return Dop853Tableau::e3[j]; }, err3);
    const double e5 = err5.cwiseQuotient(scale).squaredNorm();
    const double e3 = err3.cwiseQuotient(scale).squaredNorm();
    if (e5 == 0.0 && e3 == 0.0) return 0.0;
    return std::abs(h) * e5 / std::sqrt((e5 + 0.01 * e3) * static_cast<double>(step.size()));
  }
};

}  // namespace

OdeStatistics integrate_dop853(const OdeProblem& problem) {
  return integrate_explicit<Dop853Tableau, Dop853ErrorEstimate, Dop853DenseOutput>(problem);
}

}  // namespace ctol::ode_internal
