// Noncausal stable inversion (Picard) of the internal dynamics (41)-(42).
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/control_transform.hpp"

using namespace ctol;

namespace {

// Bounded solution of theta~'' = a43 theta~ + a44 theta~' + c exp(-t^2), in closed form:
// modes w' = lambda w + rho with rho_s = -f/(lu - ls), rho_u = f/(lu - ls), and
// int exp(-lambda tau - tau^2) over a half line = exp(lambda^2/4) (sqrt(pi)/2) erfc(...).
struct GaussianSaddle {
  double a43, a44, c;
  double ls() const { return 0.5 * (a44 - std::sqrt(a44 * a44 + 4 * a43)); }
  double lu() const { return 0.5 * (a44 + std::sqrt(a44 * a44 + 4 * a43)); }
  std::pair<double, double> solution(double t) const {
    const double gap = lu() - ls();
    const double half_root_pi = 0.5 * std::sqrt(std::numbers::pi);
    const double s = ls(), u = lu();
    const double w_s =
        -c / gap * std::exp(s * t + s * s / 4) * half_root_pi * std::erfc(-(t + s / 2));
    const double w_u = -c / gap * std::exp(u * t + u * u / 4) * half_root_pi * std::erfc(t + u / 2);
    return {w_s + w_u, s * w_s + u * w_u};
  }
};

}  // namespace

TEST_CASE("stable inversion: linear saddle against its closed-form bounded solution",
          "[stable_inversion]") {
  const GaussianSaddle exact{42.64, -2.13, 0.8};
  const double trim = 0.0227;
  // Breakpoints only bound the manoeuvre here: the forcing is smooth through them.
  const LinearSaddle saddle(trim, exact.a43, exact.a44,
                            [c = exact.c](double t) { return c * std::exp(-t * t); }, {-4.0, 4.0});
  InversionOptions options;
  options.step_s = 0.01;
  const BoundedSolution s = invert_picard(saddle, options);
  double worst_theta = 0.0, worst_rate = 0.0;
  for (std::size_t i = 0; i < s.grid.t.size(); ++i) {
    const auto [theta, rate] = exact.solution(s.grid.t[i]);
    worst_theta = std::max(worst_theta, std::abs(s.theta[i] - trim - theta));
    worst_rate = std::max(worst_rate, std::abs(s.theta_dot[i] - rate));
  }
  INFO("max error theta " << worst_theta << ", theta' " << worst_rate);
  CHECK(worst_theta < 1e-9);
  CHECK(worst_rate < 1e-9 * exact.lu());
  // A linear problem converges in one step plus the one that confirms it.
  CHECK(s.history.size() <= 2);
  // Pre-actuation: theta moves before the forcing peaks at t = 0.
  CHECK(std::abs(BoundedPitchReference(s).at(-1.0).theta - trim) > 1e-4);
}

TEST_CASE("stable inversion: the NOE bounded solution", "[stable_inversion]") {
  const ScaledModel model = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, command, 130.0);
  CHECK(dynamics.stable_eigenvalue() < 0.0);
  CHECK(dynamics.unstable_eigenvalue() > 0.0);
  const BoundedSolution s = invert_picard(dynamics);
  SECTION("converges, and the history records every iteration") {
    REQUIRE(!s.history.empty());
    CHECK(s.history.back().update_rad < 1e-10);
    for (std::size_t i = 1; i < s.history.size(); ++i) {
      CHECK(s.history[i].update_rad < s.history[i - 1].update_rad);
      CHECK(s.history[i].residual_41 > 0.0);  // recorded at every iteration
    }
    CHECK(s.history.front().residual_41 > 100 * s.history.back().residual_41);
    // Taken from the F the iteration evaluates, equal to the bit to the dynamics' own F.
    CHECK(s.history.back().residual_41 == inversion_residual(dynamics, s));
  }
  SECTION("it is bounded and starts and ends at trim, with pre-actuation") {
    CHECK(std::abs(s.theta.front() - s.trim_theta) < 1e-10);
    CHECK(std::abs(s.theta.back() - s.trim_theta) < 1e-10);
    const BoundedPitchReference reference(s);
    CHECK(std::abs(reference.at(-0.5).theta - s.trim_theta) > 1e-5);  // moves before t = 0
    CHECK(std::abs(reference.at(0.0).theta - s.trim_theta) > 1e-3);
    for (double value : s.theta) CHECK(std::abs(value) < 0.2);
  }
  SECTION("the independent residual of (41) falls with the grid step as h^4") {
    const double coarse = inversion_residual(dynamics, s);
    InversionOptions fine_options;
    fine_options.step_s = 0.005;
    const BoundedSolution fine = invert_picard(dynamics, fine_options);
    const double fine_residual = inversion_residual(dynamics, fine);
    INFO("residual " << coarse << " at h = 0.01, " << fine_residual << " at h = 0.005");
    CHECK(coarse < 1e-6);
    CHECK(fine_residual < coarse / 10.0);  // 16 for h^4: the residual measures the FD, not theta*
    // The solution itself does not depend on the step at the 1e-9 level.
    const BoundedPitchReference a(s), b(fine);
    for (double t : {-1.0, 0.0, 17.3, 60.0, 119.99, 121.0}) {
      CHECK(std::abs(a.at(t).theta - b.at(t).theta) < 1e-9);
    }
  }
  SECTION("the quintic reference interpolates the nodes and the internal dynamics") {
    const BoundedPitchReference reference(s);
    for (std::size_t i = 100; i < s.grid.t.size(); i += 997) {
      CHECK(reference.at(s.grid.t[i]).theta == Approx(s.theta[i]).margin(1e-15));
      const double middle = 0.5 * (s.grid.t[i] + s.grid.t[i + 1]);
      const PitchReferencePoint p = reference.at(middle);
      CHECK(reference.theta_ddot(middle) ==
            Approx(dynamics(p.theta, p.theta_dot, middle)).margin(1e-7));
    }
  }
}

TEST_CASE("stable inversion: a manoeuvre too aggressive for it is an error, not a trajectory",
          "[stable_inversion]") {
  const ScaledModel model = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = 130.0, .height_m = 20000.0, .duration_s = 30.0, .speed_before_mps = 130.0});
  const InternalDynamics dynamics(model, command, 130.0);
  CHECK_THROWS_AS(invert_picard(dynamics), InversionError);
}

// What a study classifies by is carried as data: the reason and every update, at full precision.
TEST_CASE("stable inversion: a failure carries its reason and its update history",
          "[stable_inversion]") {
  const ScaledModel model = scale(dc8_default());
  const auto noe = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, noe, 130.0);
  InversionOptions options;
  options.max_iterations = 3;
  try {
    invert_picard(dynamics, options);
    FAIL("three iterations do not reach 1e-10 rad");
  } catch (const InversionError& e) {
    CHECK(e.reason() == InversionFailure::out_of_iterations);
    options.max_iterations = 10;
    const BoundedSolution full = invert_picard(dynamics, options);
    REQUIRE(e.updates_rad().size() == 3);
    for (std::size_t k = 0; k < 3; ++k) CHECK(e.updates_rad()[k] == full.history[k].update_rad);
  }
  // 20 km in 30 s asks for a thrust the transform cannot give at the first iterate.
  const auto aggressive =
      std::make_shared<const NoeManeuver>(NoeParameters{.height_m = 20000.0, .duration_s = 30.0});
  try {
    invert_picard(InternalDynamics(model, aggressive, 130.0));
    FAIL("no bounded solution exists");
  } catch (const InversionError& e) {
    CHECK(e.reason() == InversionFailure::outside_domain);
  }
  const NoeManeuver step({.speed_mps = 130.0, .speed_before_mps = 100.0});
  try {
    InternalDynamics(model, std::make_shared<const NoeManeuver>(step), 130.0);
    FAIL("a speed step is refused");
  } catch (const InversionError& e) {
    CHECK(e.reason() == InversionFailure::command_not_level);
  }
  try {
    LinearSaddle(0.0, -4.0, 0.0, [](double) { return 0.0; }, {});
    FAIL("a centre is not a saddle");
  } catch (const InversionError& e) {
    CHECK(e.reason() == InversionFailure::not_saddle);
    CHECK(std::string(to_string(e.reason())) == "not_saddle");
  }
}

TEST_CASE("stable inversion: a speed step is refused (one trim serves both ends)",
          "[stable_inversion]") {
  const ScaledModel model = scale(dc8_default());
  const NoeManeuver step({.speed_mps = 130.0, .speed_before_mps = 100.0});
  CHECK_THROWS_AS(InternalDynamics(model, std::make_shared<const NoeManeuver>(step), 130.0),
                  InversionError);
  CHECK_THROWS_AS(InternalDynamics(model, std::make_shared<const NoeManeuver>(), 100.0),
                  InversionError);
}

TEST_CASE("stable inversion: bad options are input errors", "[stable_inversion]") {
  const LinearSaddle saddle(0.0, 4.0, 0.0, [](double) { return 0.0; }, {0.0, 1.0});
  InversionOptions options;
  options.tolerance_rad = 0.0;
  CHECK_THROWS_AS(invert_picard(saddle, options), InputError);
  CHECK_THROWS_AS(LinearSaddle(0.0, -4.0, 0.0, [](double) { return 0.0; }, {}), InversionError);
  CHECK_THROWS_AS(make_inversion_grid(1.0, 0.0, {}, 0.01), InputError);
}

TEST_CASE("stable inversion: the grid puts every breakpoint on a node", "[stable_inversion]") {
  const InversionGrid grid = make_inversion_grid(-5.123, 123.7, {0.0, 120.0}, 0.01);
  REQUIRE(grid.knot_index.size() == 4);
  CHECK(grid.t[grid.knot_index[1]] == 0.0);
  CHECK(grid.t[grid.knot_index[2]] == 120.0);
  for (std::size_t i = 1; i < grid.t.size(); ++i) {
    CHECK(grid.t[i] > grid.t[i - 1]);
    CHECK(grid.t[i] - grid.t[i - 1] <= 0.01 + 1e-12);
  }
}

TEST_CASE("stable inversion: F at prepared points equals F node by node, bit for bit",
          "[stable_inversion]") {
  const ScaledModel model = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, command, 130.0);
  // Before, inside and after the manoeuvre, and both sides of its breakpoints 0 and 120 s.
  const std::vector<double> t{-3.0, 0.0, 0.0, 0.37, 31.5, 60.0, 119.99, 120.0, 120.0, 125.0};
  const std::vector<int> side{+1, -1, +1, +1, +1, +1, +1, -1, +1, +1};
  const std::vector<double> theta{0.0227, 0.03, 0.03, -0.01, 0.05, 0.02, 0.0, 0.025, 0.025, 0.02};
  const std::vector<double> theta_dot{0.0, 0.013, 0.013, 0.1, -0.2, 0.0, 0.05, -0.01, -0.01, 0.0};
  const auto evaluation = dynamics.at_points(t, side);
  std::vector<double> out;
  (*evaluation)(theta, theta_dot, out);
  REQUIRE(out.size() == t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    INFO("t = " << t[i] << ", side " << side[i]);
    CHECK(out[i] == dynamics(theta[i], theta_dot[i], t[i], side[i]));
  }
  // The jump of z_c'' at t = 0 shows: the two sides differ.
  CHECK(out[1] != out[2]);

  // A demand no thrust can meet gives the same error as the node-by-node evaluation.
  const auto aggressive =
      std::make_shared<const NoeManeuver>(NoeParameters{.height_m = 20000.0, .duration_s = 30.0});
  const InternalDynamics hard(model, aggressive, 130.0);
  const std::vector<double> at{0.11};
  std::string direct;
  try {
    hard(0.0227, 0.0, 0.11);
  } catch (const InversionError& e) {
    direct = e.what();
  }
  REQUIRE_FALSE(direct.empty());
  std::vector<double> values;
  CHECK_THROWS_WITH(
      (*hard.at_points(at, {+1}))(std::vector<double>{0.0227}, std::vector<double>{0.0}, values),
      direct);
}

TEST_CASE("stable inversion: F at prepared points is the model's control transform, bit for bit",
          "[stable_inversion]") {
  // The prepared points repeat the transform's expressions (stable_inversion.cpp,
  // CommandPathEvaluation); a change of an operand's order there changes some roundings, which
  // thousands of states show. Each model takes one of its code paths: the derived equations, and
  // the printed (13)'s terms (a42_sign leaves the transform derived but on the slips' path).
  const auto command = std::make_shared<const NoeManeuver>();
  const std::vector<double> breaks = command->breakpoints();
  std::vector<double> t;
  std::vector<int> side;
  for (double time = -5.0; time <= 125.0; time += 0.0625) {
    t.push_back(time);
    side.push_back(+1);
  }
  for (double b : breaks) {
    t.insert(t.end(), {b, b});
    side.insert(side.end(), {-1, +1});
  }
  std::vector<double> theta(t.size()), theta_dot(t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    theta[i] = 0.0227 + 0.08 * std::sin(1.7 * static_cast<double>(i));
    theta_dot[i] = 0.15 * std::cos(2.3 * static_cast<double>(i));
  }
  for (const char* slips : {"", "thrust_13", "k2_13", "thrust_13,k2_13", "a42_sign"}) {
    ScaledModel model = scale(dc8_default());
    const std::string list = slips;
    model.slips.thrust_13 = list.find("thrust_13") != std::string::npos;
    model.slips.k2_13 = list.find("k2_13") != std::string::npos;
    model.slips.a42_sign = list.find("a42_sign") != std::string::npos;
    const InternalDynamics dynamics(model, command, 130.0);
    std::vector<double> out;
    (*dynamics.at_points(t, side))(theta, theta_dot, out);
    REQUIRE(out.size() == t.size());
    std::size_t differing = 0, first = 0;
    for (std::size_t i = 0; i < t.size(); ++i) {
      const double at =
          side[i] < 0 ? std::nextafter(t[i], -std::numeric_limits<double>::infinity()) : t[i];
      const CommandPoint c = scaled(command->at(at), model.g);
      State s;
      s << c.x, c.x_dot, c.z, c.z_dot, theta[i], theta_dot[i];
      const double u_m = transform_controls(model, s, {c.x_ddot, c.z_ddot}).u_m;
      if (out[i] != u_m && differing++ == 0) first = i;
    }
    INFO("slips \"" << list << "\": " << differing << " of " << t.size()
                    << " points differ, the first at t = " << t[first]);
    CHECK(differing == 0);
  }
}
