// The values of one explicit Runge-Kutta step, for the driver (explicit_runge_kutta.hpp) and the
// methods' error estimates and dense outputs: the state at its start, the solution at its end and
// the stages k_j, on fixed-size Eigen vectors for the suite's 6-state closed loops.
#pragma once

#include <Eigen/Core>
#include <array>
#include <span>
#include <utility>

#include "ctol/simulation/ode_integrator.hpp"

namespace ctol::ode_internal {

// Tableau: stages (those of a step; a[stages] holds the weights b of the solution and k[stages]
// is f at the new point, the next step's first stage), all_stages (with those of the dense
// output), the nodes c and the coefficients a.
template <class Tableau, int N>
struct RungeKuttaStages {
  using Vector = Eigen::Matrix<double, N, 1>;
  static constexpr int stages = Tableau::stages;

  explicit RungeKuttaStages(std::span<const double> y0) {
    const auto n = static_cast<Eigen::Index>(y0.size());
    for (Vector& stage : k) stage.setZero(n);
    y = Eigen::Map<const Vector>(y0.data(), n);
    y_new.setZero(n);
    work.setZero(n);
  }

  Eigen::Index size() const { return y.size(); }

  // The scale of the error of each component: rtol max(|y|, |y_new|) + atol.
  Vector error_scale(const OdeOptions& options) const {
    const double rtol = options.relative_tolerance, atol = options.absolute_tolerance;
    return (y.cwiseAbs().cwiseMax(y_new.cwiseAbs()) * rtol).array() + atol;
  }

  // target = start + sum_{j < count} (h w(j)) k_j, skipping the zero weights, in the order of j
  // (so every stage sum keeps its bits). The indices are constants: the sum is unrolled, the
  // zero terms vanish at compile time, and for the fixed size it stays in registers and is
  // stored once.
  template <int count, class Weight>
  [[gnu::flatten]] void weighted_sum(const Vector& start, double h, Weight w,
                                     Vector& target) const {
    auto add_terms = [&](Vector& sum) {
      [&]<int... j>(std::integer_sequence<int, j...>) {
        ((w(j) != 0.0 ? void(sum.noalias() += (h * w(j)) * k[j]) : void()), ...);
      }
      (std::make_integer_sequence<int, count>{});
    };
    if constexpr (N == Eigen::Dynamic) {
      target = start;
      add_terms(target);
    } else {
      Vector sum = start;
      add_terms(sum);
      target = sum;
    }
  }

  // target = y + h sum_j a[s][j] k_j over the stages before s.
  template <int s>
  void stage_state(double h, Vector& target) const {
    weighted_sum<s>(
        y, h, [](int j) { return Tableau::a[s][j]; }, target);
  }

  // Stages first .. last - 1: the state of each, then evaluate(t, state, k[s]) (f there, with
  // the driver's checks).
  template <int first, int last, class Evaluate>
  void compute_stage_range(double h, Evaluate&& evaluate) {
    [&]<int... i>(std::integer_sequence<int, i...>) {
      ((stage_state<first + i>(h, work),
        evaluate(t + Tableau::c[first + i] * h, work, k[first + i])),
       ...);
    }
    (std::make_integer_sequence<int, last - first>{});
  }

  double t = 0.0;                             // the start of the step
  Vector y, y_new, work;                      // y at t, the solution at the end, scratch
  std::array<Vector, Tableau::all_stages> k;  // k[stages] = f at the new point
};

}  // namespace ctol::ode_internal
