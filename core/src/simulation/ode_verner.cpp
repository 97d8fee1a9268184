// The Verner 7(6) driver of integrate_ode: Verner's pair (verner7_tableau.hpp) on the explicit
// driver (explicit_runge_kutta.hpp). Step control: safety factor 0.9 and step ratio 1/3 .. 6 as
// in dop853.f, proportional-integral as in Hairer's dopri5.f (beta 0.04), for a 6th-order
// estimate. Outputs inside a step come from the interpolant OdeOptions::interpolant names: the
// pair's own, a free one from the step's stages, or a two-step quintic Hermite
// (ctol/simulation/ode_integrator.hpp).
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <utility>

#include "explicit_runge_kutta.hpp"
#include "ode_integrator_internal.hpp"
#include "runge_kutta_stages.hpp"
#include "verner7_tableau.hpp"

namespace ctol::ode_internal {
namespace {

// The weighted RMS norm of the difference of the two solutions, with proportional-integral step
// control (Hairer's dopri5 with beta = 0.04): the last accepted error damps the step changes,
// which saves rejected steps.
struct Verner7ErrorEstimate {
  static constexpr double pi_beta = 0.04;

  template <class Stages, class Vector = typename Stages::Vector>
  static double norm(const Stages& step, double h, const Vector& scale) {
    Vector error;
    step.template weighted_sum<Verner7Tableau::stages>(
        Vector::Zero(step.size()), h, [](int j) { return Verner7Tableau::e[j]; }, error);
    return std::sqrt(error.cwiseQuotient(scale).squaredNorm() / static_cast<double>(step.size()));
  }
};

// The interpolant OdeOptions::interpolant names, of the last step (the Hermite one needs a step
// before it in this segment; without one the pair's own serves).
template <class Stages>
class Verner7DenseOutput {
 public:
  using Vector = typename Stages::Vector;
  using Tableau = Verner7Tableau;
  static constexpr int stages = Tableau::stages;

  Verner7DenseOutput(const OdeOptions& options, Eigen::Index size)
      : interpolant_(options.interpolant) {
    for (Vector& f : dense_) f.setZero(size);
    y_before_.setZero(size);
    f_before_.setZero(size);
    for (Vector& d : hermite_) d.setZero(size);
  }

  void start_segment() { h_before_ = 0.0; }  // no step before in this segment yet

  // Before the step's end becomes the next one's start: what the Hermite interpolant keeps.
  void step_accepted(const Stages& step, double h) {
    if (interpolant_ == OdeInterpolant::hermite) {
      y_before_ = step.y;
      f_before_ = step.k[0];
      h_before_ = h;
    }
  }

  template <class Evaluate>
  void prepare(Stages& step, double h, Evaluate&& evaluate) {
    prepared_ = interpolant_;
    if (prepared_ == OdeInterpolant::hermite && h_before_ == 0.0)
      prepared_ = OdeInterpolant::method;
    switch (prepared_) {
      case OdeInterpolant::free:
        prepare_free_output(step, h);
        break;
      case OdeInterpolant::hermite:
        prepare_hermite_output(step, h);
        break;
      case OdeInterpolant::method:
        prepare_own_output(step, h, evaluate);
        break;
    }
  }

  // y at t + x h, 0 < x < 1, from what prepare made.
  void interpolate(const Stages& step, double x, Vector& y) const {
    if (prepared_ == OdeInterpolant::hermite) {
      y = hermite_[4];
      y *= x + hermite_r_;
      y += hermite_[3];
      y *= x - 1.0;
      y += hermite_[2];
      y *= x - 1.0;
      y += hermite_[1];
      y *= x * x;
      y += x * hermite_[0];
      y += step.y;
      return;
    }
    if (prepared_ == OdeInterpolant::free) {
      horner<Tableau::free_degree>(step, x, y);
    } else {
      horner<Tableau::dense_degree>(step, x, y);
    }
  }

 private:
  // The extra stages and the coefficients of the pair's own interpolant (k[stages] is f at the
  // step's end).
  template <class Evaluate>
  void prepare_own_output(Stages& step, double h, Evaluate& evaluate) {
    step.template compute_stage_range<stages + 1, Tableau::all_stages>(h, evaluate);
    [&]<int... p>(std::integer_sequence<int, p...>) {
      (step.template weighted_sum<Tableau::all_stages>(
           Vector::Zero(step.size()), h, [](int j) { return Tableau::dense[p][j]; }, dense_[p]),
       ...);
    }
    (std::make_integer_sequence<int, Tableau::dense_degree>{});
  }

  // The coefficients of the free interpolant: no evaluations.
  void prepare_free_output(const Stages& step, double h) {
    [&]<int... p>(std::integer_sequence<int, p...>) {
      (step.template weighted_sum<stages + 1>(
           Vector::Zero(step.size()), h, [](int j) { return Tableau::free_dense[p][j]; },
           dense_[p]),
       ...);
    }
    (std::make_integer_sequence<int, Tableau::free_degree>{});
  }

  // The quintic Hermite interpolant in x = (t - t_start) / h through y and h f at x = 0 and 1
  // and at x = -r, the start of the step before (r = its length / h): Newton's divided
  // differences on the nodes 0, 0, 1, 1, -r, -r, with y + x hf(0) + x^2 [d012 + (x - 1) (d0123
  // + (x - 1) (d01234 + (x + r) d012345))]. Its error is y^(6) x^2 (x - 1)^2 (x + r)^2 h^6 / 720.
  void prepare_hermite_output(const Stages& step, double h) {
    const double r = h_before_ / h;
    const Vector g0 = h * step.k[0], g1 = h * step.k[stages], g_before = h * f_before_;
    const Vector chord = step.y_new - step.y;                        // [0, 1]
    const Vector chord_before = (step.y_new - y_before_) / (1 + r);  // [1, -r]
    const Vector d012 = chord - g0, d123 = g1 - chord;
    const Vector d234 = (g1 - chord_before) / (1 + r), d345 = (chord_before - g_before) / (1 + r);
    const Vector d0123 = d123 - d012, d1234 = (d123 - d234) / r, d2345 = (d234 - d345) / (1 + r);
    const Vector d01234 = (d0123 - d1234) / r, d12345 = (d1234 - d2345) / r;
    hermite_ = {g0, d012, d0123, d01234, (d01234 - d12345) / r};
    hermite_r_ = r;
  }

  // The pair's own interpolant or the free one: y + x (D0 + x (D1 + ... + x D(terms - 1))).
  template <int terms>
  void horner(const Stages& step, double x, Vector& y) const {
    y = dense_[terms - 1];
    for (int p = terms - 2; p >= 0; --p) {
      y *= x;
      y += dense_[p];
    }
    y = step.y + x * y;
  }

  OdeInterpolant interpolant_;                        // what the options ask for
  OdeInterpolant prepared_ = OdeInterpolant::method;  // what prepare made
  std::array<Vector, Tableau::dense_degree> dense_;   // coefficients of the interpolant
  // OdeInterpolant::hermite: y and f at the start of the step before, its length (0: none in this
  // segment), and the interpolant's coefficients.
  Vector y_before_, f_before_;
  double h_before_ = 0.0, hermite_r_ = 0.0;
  std::array<Vector, 5> hermite_;
};

}  // namespace

OdeStatistics integrate_verner7(const OdeProblem& problem) {
  return integrate_explicit<Verner7Tableau, Verner7ErrorEstimate, Verner7DenseOutput>(problem);
}

}  // namespace ctol::ode_internal
