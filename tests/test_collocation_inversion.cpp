// Collocation (Newton) stable inversion: closed-form linear saddles, agreement with Picard on the
// NOE manoeuvre, Newton's convergence and its failures.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/reference/commands.hpp"

using ctol::BoundedSolution;
using ctol::CollocationOptions;

namespace {

// theta~'' = a43 theta~ + a44 theta~' + f(t): a saddle with eigenvalues -1 and 2 (a43 = 2,
// a44 = 1). Its bounded solution in modal form is theta~ = -(I_s + I_u)/(lu - ls),
// theta~' = -(ls I_s + lu I_u)/(lu - ls), with I_s = int_{-inf}^t e^{ls (t - s)} f(s) ds and
// I_u = int_t^inf e^{lu (t - s)} f(s) ds, both in closed form for the forcings below.
constexpr double kA43 = 2.0, kA44 = 1.0, kLs = -1.0, kLu = 2.0, kTrim = 0.1;

struct Exact {
  double theta, theta_dot;
};

Exact from_integrals(double Is, double Iu) {
  const double gap = kLu - kLs;
  return {kTrim - (Is + Iu) / gap, -(kLs * Is + kLu * Iu) / gap};
}

// f = amplitude exp(-t^2 / (2 sigma^2)): the convolutions are erfc's after completing the square.
constexpr double kAmplitude = 3.0, kSigma = 0.7;
double gaussian(double t) {
  return kAmplitude * std::exp(-t * t / (2.0 * kSigma * kSigma));
}
Exact gaussian_exact(double t) {
  const double a = -kLs, b = kLu, s2 = kSigma * kSigma, root2 = std::sqrt(2.0);
  const double scale = kAmplitude * kSigma * std::sqrt(std::numbers::pi / 2.0);
  const double Is =
      scale * std::exp(a * a * s2 / 2.0 - a * t) * std::erfc((a * s2 - t) / (kSigma * root2));
  const double Iu =
      scale * std::exp(b * b * s2 / 2.0 + b * t) * std::erfc((b * s2 + t) / (kSigma * root2));
  return from_integrals(Is, Iu);
}

// f = amplitude on [0, T), 0 elsewhere, right-continuous like the commands: F jumps at 0 and T.
constexpr double kPulseEnd = 3.0;
double pulse(double t) {
  return t >= 0.0 && t < kPulseEnd ? kAmplitude : 0.0;
}
Exact pulse_exact(double t) {
  const double a = -kLs, b = kLu, T = kPulseEnd;
  double Is = 0.0, Iu = 0.0;
  if (t < 0.0) {
    Iu = std::exp(b * t) * (1.0 - std::exp(-b * T)) / b;
  } else if (t <= T) {
    Is = (1.0 - std::exp(-a * t)) / a;
    Iu = (1.0 - std::exp(-b * (T - t))) / b;
  } else {
    Is = (std::exp(-a * (t - T)) - std::exp(-a * t)) / a;
  }
  return from_integrals(kAmplitude * Is, kAmplitude * Iu);
}

// The saddle with the Gaussian (smooth; the breakpoints only bound it) or the pulse (F jumps
// at its breakpoints). LinearSaddle takes the forcing's left limit at t for side = -1.
ctol::LinearSaddle linear_saddle(bool with_pulse) {
  if (with_pulse) {
    return {kTrim, kA43, kA44, pulse, {0.0, kPulseEnd}};
  }
  return {kTrim, kA43, kA44, gaussian, {-4.0, 4.0}};
}

struct Errors {
  double theta = 0.0, theta_dot = 0.0, theta_ddot = 0.0;
};

template <class ExactFn>
Errors errors_against(const BoundedSolution& s, ExactFn exact, const ctol::SaddleDynamics& F) {
  Errors e;
  for (std::size_t i = 0; i < s.grid.t.size(); ++i) {
    const double t = s.grid.t[i];
    const Exact x = exact(t);
    e.theta = std::max(e.theta, std::abs(s.theta[i] - x.theta));
    e.theta_dot = std::max(e.theta_dot, std::abs(s.theta_dot[i] - x.theta_dot));
    // theta'' on both sides from the exact state: checks the one-sided values at the knots.
    e.theta_ddot =
        std::max(e.theta_ddot, std::abs(s.theta_ddot_left[i] - F(x.theta, x.theta_dot, t, -1)));
    e.theta_ddot =
        std::max(e.theta_ddot, std::abs(s.theta_ddot_right[i] - F(x.theta, x.theta_dot, t, +1)));
  }
  return e;
}

// The paper's manoeuvre (250 m in 120 s at 130 m/s), built once for the tests below.
const ctol::InternalDynamics& noe_dynamics() {
  static const auto command = std::make_shared<const ctol::NoeManeuver>();
  static const ctol::InternalDynamics dynamics(ctol::scale(ctol::dc8_default()), command, 130.0);
  return dynamics;
}

}  // namespace

TEST_CASE("collocation: linear saddle with a smooth bump matches the closed form",
          "[collocation]") {
  const ctol::LinearSaddle saddle = linear_saddle(false);
  const BoundedSolution s = ctol::invert_collocation(saddle);
  CHECK(s.method == "collocation");
  CHECK(s.trim_theta == kTrim);
  REQUIRE(s.theta.size() == s.grid.t.size());
  const Errors e = errors_against(s, gaussian_exact, saddle);
  INFO("errors: theta " << e.theta << ", theta' " << e.theta_dot << ", theta'' " << e.theta_ddot);
  CHECK(e.theta < 1e-9);
  CHECK(e.theta_dot < 1e-9);
  CHECK(e.theta_ddot < 1e-9);
  // Linear F: Newton would be exact in one step but for the central-difference Jacobian's
  // ~1e-10 relative error, so the second update is ~1e-11 and the third at rounding.
  CHECK(s.history.size() <= 3);
  CHECK(s.history.back().update_rad < 1e-12);
  CHECK(s.history.back().residual_41 < 1e-6);
}

TEST_CASE("collocation: linear saddle with a pulse (jumps of F) keeps fourth order",
          "[collocation]") {
  const ctol::LinearSaddle saddle = linear_saddle(true);
  CollocationOptions coarse;
  coarse.step_s = 0.02;
  CollocationOptions fine;  // 0.01
  const BoundedSolution s_coarse = ctol::invert_collocation(saddle, coarse);
  const BoundedSolution s = ctol::invert_collocation(saddle, fine);
  // The knots are nodes, with theta'' jumping by the pulse's amplitude across them.
  for (std::size_t k = 1; k + 1 < s.grid.knot_index.size(); ++k) {
    const std::size_t i = s.grid.knot_index[k];
    CHECK(std::abs(s.theta_ddot_right[i] - s.theta_ddot_left[i]) ==
          Approx(kAmplitude).epsilon(1e-9));
  }
  const Errors e = errors_against(s, pulse_exact, saddle);
  const Errors e_coarse = errors_against(s_coarse, pulse_exact, saddle);
  INFO("step 0.01 errors: theta " << e.theta << ", theta' " << e.theta_dot << ", theta'' "
                                  << e.theta_ddot << "; theta at 0.02: " << e_coarse.theta);
  CHECK(e.theta < 1e-9);
  CHECK(e.theta_dot < 1e-9);
  CHECK(e.theta_ddot < 1e-9);
  // A 4th-order scheme: halving the step divides the error by ~16. A knot evaluated on the
  // wrong side would bring it down to first order.
  const double ratio = e_coarse.theta / e.theta;
  CHECK(ratio > 12.0);
  CHECK(ratio < 20.0);
}

TEST_CASE("collocation: agrees with Picard on the DC-8 NOE manoeuvre", "[collocation]") {
  const ctol::InternalDynamics& dyn = noe_dynamics();
  const BoundedSolution c = ctol::invert_collocation(dyn);
  ctol::InversionOptions picard_options;
  picard_options.tolerance_rad = 1e-12;  // so Picard's iteration error is far below the test's
  const BoundedSolution p = ctol::invert_picard(dyn, picard_options);
  REQUIRE(c.grid.t == p.grid.t);
  REQUIRE(c.grid.knot_index == p.grid.knot_index);
  double theta_gap = 0.0, theta_dot_gap = 0.0;
  for (std::size_t i = 0; i < c.grid.t.size(); ++i) {
    theta_gap = std::max(theta_gap, std::abs(c.theta[i] - p.theta[i]));
    theta_dot_gap = std::max(theta_dot_gap, std::abs(c.theta_dot[i] - p.theta_dot[i]));
  }
  // theta' of a mode is lambda theta: the matching tolerance is the fastest rate times 1e-8.
  const double rate = std::max(-dyn.stable_eigenvalue(), dyn.unstable_eigenvalue());
  INFO("max |theta_c - theta_p| = " << theta_gap << " rad, max |theta'_c - theta'_p| = "
                                    << theta_dot_gap << " rad/s");
  CHECK(theta_gap < 1e-8);
  CHECK(theta_dot_gap < 1e-8 * rate);
}

TEST_CASE("collocation: Newton converges quadratically on the DC-8 NOE manoeuvre",
          "[collocation]") {
  const ctol::InternalDynamics& dyn = noe_dynamics();
  const BoundedSolution s = ctol::invert_collocation(dyn);
  INFO("Newton iterations: " << s.history.size());
  // Observed 3: 5e-2, 2e-6, 6e-16 rad.
  REQUIRE(s.history.size() >= 2);
  CHECK(s.history.size() <= 4);
  for (std::size_t k = 0; k < s.history.size(); ++k) {
    CHECK(s.history[k].iteration == static_cast<int>(k) + 1);
    if (k > 0) CHECK(s.history[k].update_rad < s.history[k - 1].update_rad);
  }
  CHECK(s.history.back().update_rad < CollocationOptions{}.tolerance_rad);
  // The residual is dominated by the 4th-order finite differences inside inversion_residual
  // itself (Picard's is the same size, ~6e-8), against theta'' of order 1 rad/s^2.
  INFO("residual_41 = " << s.history.back().residual_41);
  CHECK(s.history.back().residual_41 < 1e-6);
  CHECK(s.history.back().residual_41 == ctol::inversion_residual(dyn, s));
  // theta'' jumps only at the breakpoints 0 and T, where z_c'' does.
  int jumps = 0, wrong = 0;
  for (std::size_t i = 0; i < s.grid.t.size(); ++i) {
    const bool breakpoint = s.grid.t[i] == 0.0 || s.grid.t[i] == 120.0;
    const double jump = std::abs(s.theta_ddot_left[i] - s.theta_ddot_right[i]);
    if (breakpoint && jump > 1e-3) ++jumps;
    if (!breakpoint && jump != 0.0) ++wrong;
  }
  CHECK(jumps == 2);
  CHECK(wrong == 0);
}

TEST_CASE("collocation: too aggressive a manoeuvre ends in InversionError", "[collocation]") {
  const ctol::ScaledModel model = ctol::scale(ctol::dc8_default());
  SECTION("no real thrust at trim: 20 km in 30 s") {
    ctol::NoeParameters parameters;
    parameters.height_m = 20000.0;
    parameters.duration_s = 30.0;
    const auto command = std::make_shared<const ctol::NoeManeuver>(parameters);
    const ctol::InternalDynamics dyn(model, command, 130.0);
    CHECK_THROWS_AS(ctol::invert_collocation(dyn), ctol::InversionError);
  }
  SECTION("Newton leaves its basin: 5 km in 30 s") {
    ctol::NoeParameters parameters;
    parameters.height_m = 5000.0;
    parameters.duration_s = 30.0;
    const auto command = std::make_shared<const ctol::NoeManeuver>(parameters);
    const ctol::InternalDynamics dyn(model, command, 130.0);
    CHECK_THROWS_AS(ctol::invert_collocation(dyn), ctol::InversionError);
    CHECK_THROWS_WITH(ctol::invert_collocation(dyn),
                      Catch::Contains("diverges") && Catch::Contains("updates: 1:"));
    try {
      ctol::invert_collocation(dyn);
    } catch (const ctol::InversionError& e) {
      CHECK(e.reason() == ctol::InversionFailure::growing);
      REQUIRE(e.updates_rad().size() >= 2);
      CHECK(e.updates_rad().back() > e.updates_rad()[e.updates_rad().size() - 2]);
    }
  }
  SECTION("too few iterations: the history is reported") {
    CollocationOptions options;
    options.max_iterations = 2;
    CHECK_THROWS_WITH(ctol::invert_collocation(noe_dynamics(), options),
                      Catch::Contains("does not converge") && Catch::Contains("updates: 1:"));
  }
}

TEST_CASE("collocation: bad options are InputError", "[collocation]") {
  const ctol::LinearSaddle saddle = linear_saddle(false);
  CollocationOptions options;
  options.tolerance_rad = 0.0;
  CHECK_THROWS_AS(ctol::invert_collocation(saddle, options), ctol::InputError);
  options = {};
  options.max_iterations = 0;
  CHECK_THROWS_AS(ctol::invert_collocation(saddle, options), ctol::InputError);
  options = {};
  options.step_s = -0.01;
  CHECK_THROWS_AS(ctol::invert_collocation(saddle, options), ctol::InputError);
}

TEST_CASE("collocation: agrees with Picard on the printed (13)-(14) as well", "[collocation]") {
  ctol::ScaledModel model = ctol::scale(ctol::dc8_default());
  const ctol::ScaledModel derived = model;
  model.slips = ctol::parse_slips("thrust_13,k2_13,quadratic_14");
  const auto command = std::make_shared<const ctol::NoeManeuver>(ctol::NoeParameters{});
  const ctol::InternalDynamics slipped(model, command, 130.0);
  const ctol::InternalDynamics plain(derived, command, 130.0);
  // The slips reach the linearisation the inversion starts from.
  CHECK(slipped.trim_theta() != plain.trim_theta());
  CHECK(slipped.a44() == Approx(0.0).margin(1e-8));
  const BoundedSolution c = ctol::invert_collocation(slipped);
  ctol::InversionOptions picard_options;
  picard_options.tolerance_rad = 1e-12;
  const BoundedSolution p = ctol::invert_picard(slipped, picard_options);
  REQUIRE(c.grid.t == p.grid.t);
  double gap = 0.0;
  for (std::size_t i = 0; i < c.grid.t.size(); ++i) {
    gap = std::max(gap, std::abs(c.theta[i] - p.theta[i]));
  }
  CHECK(gap < 1e-8);
  // theta*(0) of the printed equations differs from the derived one (0.025366 against 0.025042).
  const BoundedSolution d = ctol::invert_picard(plain, picard_options);
  auto at_zero = [](const BoundedSolution& s) {
    const auto node = std::find(s.grid.t.begin(), s.grid.t.end(), 0.0);
    REQUIRE(node != s.grid.t.end());
    return s.theta[static_cast<std::size_t>(node - s.grid.t.begin())];
  };
  CHECK(std::abs(at_zero(p) - at_zero(d)) > 1e-4);
}
