// The explicit Runge-Kutta driver of integrate_ode, one template for the suite's DOP853
// (ode_dop853.cpp) and Verner 7(6) (ode_verner.cpp): the segments between breakpoints, the
// checks of f, the step loop with its step-size control and domain retry, Hairer's starting
// step, and the outputs. On fixed-size Eigen vectors for the suite's 6-state closed loop: no
// function pointers per vector operation, unlike SUNDIALS' N_Vector.
//
// The method is a tableau and two policies:
//   Tableau        name, order (of the solution carried on), stages, all_stages, c, a
//                  (RungeKuttaStages)
//   ErrorEstimate  static double norm(const Stages&, double h, const Vector& scale): the
//                  RMS norm of the step's error estimate over scale (Stages::error_scale); pi_beta:
//                  0 for the step control of dop853.f, > 0 for proportional-integral control as in
//                  Hairer's dopri5.f
//   DenseOutput    DenseOutput<Stages>(const OdeOptions&, Eigen::Index size), with
//                  start_segment(), step_accepted(stages, h) (before the step's end becomes
//                  the next one's start), prepare(stages, h, evaluate) and
//                  interpolate(stages, x, y): y at t + x h, 0 < x < 1
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "ode_integrator_internal.hpp"
#include "runge_kutta_stages.hpp"

namespace ctol::ode_internal {

template <class Tableau, class ErrorEstimate, template <class> class DenseOutput, int N>
class ExplicitRungeKutta {
 public:
  using Stages = RungeKuttaStages<Tableau, N>;
  using Vector = typename Stages::Vector;
  static constexpr int stages = Tableau::stages;
  // The local error is of order `order`: h scales as error^(1/order).
  static constexpr double error_exponent = 1.0 / Tableau::order;
  static constexpr double pi_beta = ErrorEstimate::pi_beta;
  static constexpr double pi_exponent = error_exponent - 0.75 * pi_beta;
  // Step-size control of dop853.f: safety factor, step ratio bounds 1/3 .. 6.
  static constexpr double safety = 0.9, shrink_limit = 1.0 / 3.0, growth_limit = 6.0;

  explicit ExplicitRungeKutta(const OdeProblem& problem)
      : p_(problem),
        options_(*problem.options),
        n_(static_cast<Eigen::Index>(problem.dimension)),
        step_(problem.y0.first(problem.dimension)),
        output_(options_, n_) {}

  OdeStatistics run() {
    const double tiny = time_tolerance(p_);
    step_.t = p_.t0;
    emit_outputs_up_to(step_.t, tiny, false);
    const std::vector<double> stops = segment_stops(p_, tiny);
    for (std::size_t segment = 0; segment < stops.size(); ++segment) {
      if (segment > 0) ++statistics_.restarts;
      integrate_segment(stops[segment], tiny);
    }
    return statistics_;
  }

 private:
  // f at (t, y) into dydt, with the checks and the left limit at the segment end, as in the
  // SUNDIALS drivers (ode_sundials.cpp).
  void evaluate(double t, const Vector& y, Vector& dydt) {
    const auto size = static_cast<std::size_t>(n_);
    // allFinite is one vectorised pass; the index is looked for only on failure.
    if (!y.allFinite()) {
      check_finite(std::span<const double>(y.data(), size), true, t, bad_);
      fail("RHS_NONFINITE", "");
    }
    const double t_f = t >= segment_end_ ? before_segment_end_ : t;
    dydt.setConstant(n_, std::numeric_limits<double>::quiet_NaN());  // unwritten entries show
    ++statistics_.rhs_evaluations;
    (*p_.f)(t_f, std::span<const double>(y.data(), size), std::span<double>(dydt.data(), size));
    if (!dydt.allFinite()) {
      check_finite(std::span<const double>(dydt.data(), size), false, t, bad_);
      fail("RHS_NONFINITE", "");
    }
  }

  // evaluate, for the stages and the dense output.
  auto evaluator() {
    return [this](double t, const Vector& y, Vector& dydt) { evaluate(t, y, dydt); };
  }

  [[noreturn]] void fail(const char* flag, const std::string& message) const {
    throw_integration_error(Tableau::name, step_.t, flag, bad_, message,
                            std::span<const double>(step_.y.data(), static_cast<std::size_t>(n_)));
  }

  // One segment [t, stop]: f restarts at t (right-continuous), steps end exactly on stop.
  void integrate_segment(double stop, double tiny) {
    segment_end_ = stop;
    output_.start_segment();
    before_segment_end_ = std::nextafter(stop, -std::numeric_limits<double>::infinity());
    evaluate(step_.t, step_.y, step_.k[0]);
    double h = initial_step(stop - step_.t);
    bool rejected = false;
    while (step_.t < stop) {
      if (++steps_since_output_ > options_.max_steps_between_outputs)
        fail("TOO_MUCH_WORK", std::to_string(options_.max_steps_between_outputs) +
                                  " steps without reaching the next output time");
      if (!(h > 4.0 * std::numeric_limits<double>::epsilon() * std::abs(step_.t)))
        fail("STEP_TOO_SMALL", "step size " + format_number(h) + " at the roundoff of t");
      const bool last = step_.t + 1.01 * h >= stop;
      if (last) h = stop - step_.t;
      const double t_new = last ? stop : step_.t + h;
      double error = 0.0;
      if (!domain_.within_domain(
              step_.t, h, [&] { error = attempt_step(h, t_new); }, statistics_)) {
        h = domain_.retry_step();  // a step too long for the domain of f (DomainRetry)
        rejected = true;
        continue;
      }
      if (error <= 1.0) {
        ++statistics_.steps;
        emit_outputs_up_to(t_new, tiny, true, h);
        output_.step_accepted(step_, h);
        step_.y.swap(step_.y_new);
        step_.k[0].swap(step_.k[stages]);
        step_.t = t_new;
        double next = h * std::clamp(step_ratio(error), shrink_limit, growth_limit);
        if (rejected) next = std::min(next, h);
        h = limit_step(domain_.next_step(step_.t, next));
        rejected = false;
      } else {
        ++statistics_.error_test_failures;
        h *= std::max(shrink_limit, safety * std::pow(error, -error_exponent));
        rejected = true;
      }
    }
  }

  // The ratio of the next step to an accepted one. Proportional-integral (pi_beta > 0): the last
  // accepted error damps the step changes, which saves rejected steps.
  double step_ratio(double error) {
    if constexpr (pi_beta > 0.0) {
      const double ratio = error > 0.0 ? safety * std::pow(error, -pi_exponent) *
                                             std::pow(last_accepted_error_, pi_beta)
                                       : growth_limit;
      last_accepted_error_ = std::max(error, 1e-4);
      return ratio;
    } else {
      return error > 0.0 ? safety * std::pow(error, -error_exponent) : growth_limit;
    }
  }

  // The step's stages and error and, when the error accepts it, f at its end: every evaluation of
  // f that a step too long can take outside the domain of f.
  double attempt_step(double h, double t_new) {
    step_.template compute_stage_range<1, stages>(h, evaluator());
    step_.template stage_state<stages>(h, step_.y_new);
    const double error = ErrorEstimate::norm(step_, h, step_.error_scale(options_));
    if (error <= 1.0) evaluate(t_new, step_.y_new, step_.k[stages]);
    return error;
  }

  double limit_step(double h) const {
    return options_.max_step > 0.0 ? std::min(h, options_.max_step) : h;
  }

  // The starting step of Hairer's hinit: from |y|, |f| and a difference quotient of f.
  double initial_step(double interval) {
    const double rtol = options_.relative_tolerance, atol = options_.absolute_tolerance;
    const auto rms = [this](const Vector& v) { return std::sqrt(v.squaredNorm() / n_); };
    const Vector& y = step_.y;
    const Vector scale = (y.cwiseAbs() * rtol).array() + atol;
    const double d0 = rms(y.cwiseQuotient(scale)), d1 = rms(step_.k[0].cwiseQuotient(scale));
    double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
    h0 = limit_step(std::min(h0, interval));
    step_.work = y + h0 * step_.k[0];
    evaluate(step_.t + h0, step_.work, step_.k[1]);
    const double d2 = rms((step_.k[1] - step_.k[0]).cwiseQuotient(scale)) / h0;
    const double h1 = (d1 <= 1e-15 && d2 <= 1e-15)
                          ? std::max(1e-6, h0 * 1e-3)
                          : std::pow(0.01 / std::max(d1, d2), error_exponent);
    return limit_step(std::min({100.0 * h0, h1, interval}));
  }

  // Hands every output time up to t_new (within tiny) to the observer: the solution at t_new
  // itself, the dense output inside the step (prepared on the first such time), y at the start.
  void emit_outputs_up_to(double t_new, double tiny, bool stepped, double h = 0.0) {
    bool dense_ready = false;
    const std::span<const double> times = p_.output_times;
    const auto size = static_cast<std::size_t>(n_);
    while (next_output_ < times.size() && times[next_output_] - t_new <= tiny) {
      const double t_out = times[next_output_];
      const Vector* y = &step_.y;
      if (stepped && t_new - t_out <= tiny) {
        y = &step_.y_new;
      } else if (stepped) {
        if (!dense_ready) output_.prepare(step_, h, evaluator());
        dense_ready = true;
        output_.interpolate(step_, (t_out - step_.t) / h, step_.work);
        y = &step_.work;
      }
      ++next_output_;
      steps_since_output_ = 0;
      if (*p_.observer) (*p_.observer)(t_out, std::span<const double>(y->data(), size));
    }
  }

  const OdeProblem& p_;
  const OdeOptions& options_;
  Eigen::Index n_;
  Stages step_;
  DenseOutput<Stages> output_;
  double last_accepted_error_ = 1e-4;  // pi_beta > 0
  double segment_end_ = std::numeric_limits<double>::infinity();
  double before_segment_end_ = std::numeric_limits<double>::infinity();
  std::size_t next_output_ = 0;
  long steps_since_output_ = 0;
  NonFiniteValue bad_;
  OdeStatistics statistics_;
  DomainRetry domain_;
};

// The suite's closed loops have 6 states: that size gets fixed-size vectors.
template <class Tableau, class ErrorEstimate, template <class> class DenseOutput>
OdeStatistics integrate_explicit(const OdeProblem& problem) {
  if (problem.dimension == 6)
    return ExplicitRungeKutta<Tableau, ErrorEstimate, DenseOutput, 6>(problem).run();
  return ExplicitRungeKutta<Tableau, ErrorEstimate, DenseOutput, Eigen::Dynamic>(problem).run();
}

}  // namespace ctol::ode_internal
