// The Verner 7(6) driver: the order of its steps and of its interpolant, measured on fixed steps
// (max_step with a loose tolerance, so no step is rejected or shortened) against a closed form.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "ctol/simulation/ode_integrator.hpp"

using ctol::OdeInterpolant;
using ctol::OdeMethod;
using ctol::OdeOptions;

namespace {

// x'' = -x + cos(2 t) from x(0) = 1, x'(0) = 1 (non-autonomous, so the nodes c_i are exercised):
// x = (4/3) cos t + sin t - (1/3) cos 2t. f(0) is not 0, so the first step is already max_step.
std::array<double, 2> exact(double t) {
  return {4.0 / 3.0 * std::cos(t) + std::sin(t) - std::cos(2.0 * t) / 3.0,
          -4.0 / 3.0 * std::sin(t) + std::cos(t) + 2.0 / 3.0 * std::sin(2.0 * t)};
}

struct FixedStepRun {
  double end_error = 0.0;       // at the last step's end
  double interior_error = 0.0;  // largest over outputs inside steps (the interpolant's)
  ctol::OdeStatistics statistics;
};

// Steps of h over [0, 8]; outputs at the step ends and at 0.3 and 0.7 of every step.
FixedStepRun run_with_step(double h, OdeInterpolant interpolant = OdeInterpolant::method) {
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -y[0] + std::cos(2.0 * t);
  };
  const int steps = static_cast<int>(std::lround(8.0 / h));
  std::vector<double> times;
  for (int i = 0; i < steps; ++i) {
    for (double x : {0.0, 0.3, 0.7}) times.push_back((i + x) * h);
  }
  times.push_back(steps * h);
  OdeOptions options;
  options.method = OdeMethod::verner7;
  options.relative_tolerance = options.absolute_tolerance = 0.5;
  options.max_step = h;
  options.interpolant = interpolant;
  FixedStepRun run;
  auto observer = [&](double t, std::span<const double> y) {
    const auto ref = exact(t);
    const double error = std::max(std::abs(y[0] - ref[0]), std::abs(y[1] - ref[1]));
    const double phase = t / h - std::floor(t / h + 1e-9);
    if (phase > 0.1) run.interior_error = std::max(run.interior_error, error);
    run.end_error = error;
  };
  const std::vector<double> y0{1.0, 1.0};
  run.statistics = ctol::integrate_ode(2, f, 0.0, y0, times, {}, observer, options);
  return run;
}

}  // namespace

TEST_CASE("ode: Verner 7(6) steps are of order 7", "[ode][verner]") {
  const FixedStepRun coarse = run_with_step(0.4), fine = run_with_step(0.2);
  REQUIRE(coarse.statistics.steps == 20);
  REQUIRE(fine.statistics.steps == 40);
  CHECK(coarse.statistics.error_test_failures == 0);
  CHECK(fine.statistics.error_test_failures == 0);
  // Global error of a 7th-order method: C h^7, so halving h divides it by 2^7 = 128.
  const double order = std::log2(coarse.end_error / fine.end_error);
  INFO("end errors " << coarse.end_error << ", " << fine.end_error << ": order " << order);
  CHECK(fine.end_error > 1e-13);  // above roundoff, so the ratio measures the method
  CHECK(order > 6.6);
  CHECK(order < 7.6);
}

TEST_CASE("ode: Verner 7(6) interpolant is of order 7 inside the steps", "[ode][verner]") {
  const FixedStepRun coarse = run_with_step(0.4), fine = run_with_step(0.2);
  // Local interpolation error O(h^8) on top of the global O(h^7): 2^7 per halving. A lower-degree
  // interpolant (as ARKODE's of degree 5) would show 2^6 at most.
  const double order = std::log2(coarse.interior_error / fine.interior_error);
  INFO("interior errors " << coarse.interior_error << ", " << fine.interior_error << ": order "
                          << order);
  CHECK(order > 6.6);
  CHECK(order < 7.6);
}

TEST_CASE("ode: Verner 7(6) takes 10 evaluations a step and 5 more for outputs inside it",
          "[ode][verner]") {
  const FixedStepRun run = run_with_step(0.4);
  // f(t0), hinit's difference quotient, then per step 9 stages and f at the new point, and per
  // step with an output inside it the 5 extra stages of the interpolant.
  CHECK(run.statistics.rhs_evaluations == 2 + 20 * 10 + 20 * 5);
}

TEST_CASE("ode: Verner 7(6) on the registry's tolerances matches a tight reference",
          "[ode][verner]") {
  const std::vector<double> times{0.0, 8.0};
  double y_end = 0.0;
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -y[0] + std::cos(2.0 * t);
  };
  OdeOptions options;
  options.method = OdeMethod::verner7;
  auto observer = [&](double, std::span<const double> y) { y_end = y[0]; };
  const std::vector<double> y0{1.0, 1.0};
  const auto stats = ctol::integrate_ode(2, f, 0.0, y0, times, {}, observer, options);
  INFO("steps " << stats.steps);
  CHECK(std::abs(y_end - exact(8.0)[0]) < 1e-9);
  CHECK(ctol::describe(options) == "verner7");
}

TEST_CASE("ode: Verner 7(6)'s free and Hermite interpolants err as h^6 inside the steps",
          "[ode][verner]") {
  for (const OdeInterpolant interpolant : {OdeInterpolant::free, OdeInterpolant::hermite}) {
    const FixedStepRun coarse = run_with_step(0.1, interpolant),
                       fine = run_with_step(0.05, interpolant);
    // Local interpolation error O(h^6) (order 5: the free one; a quintic: the Hermite one) over
    // the global O(h^7): 2^6 per halving.
    const double order = std::log2(coarse.interior_error / fine.interior_error);
    INFO(ctol::describe({.method = OdeMethod::verner7, .interpolant = interpolant})
         << ": interior errors " << coarse.interior_error << ", " << fine.interior_error
         << ": order " << order);
    CHECK(order > 5.6);
    CHECK(order < 6.5);
    // The steps themselves are the pair's, whatever the interpolant.
    CHECK(coarse.end_error == run_with_step(0.1).end_error);
    CHECK(fine.interior_error > 1e-13);  // above roundoff, so the ratio measures the interpolant
  }
}

TEST_CASE("ode: Verner 7(6)'s free and Hermite interpolants take no evaluations", "[ode][verner]") {
  // f(t0), hinit's difference quotient and 10 evaluations per step; the Hermite interpolant
  // needs a step before it, so the first step uses the pair's own interpolant (5 evaluations).
  CHECK(run_with_step(0.4, OdeInterpolant::free).statistics.rhs_evaluations == 2 + 20 * 10);
  CHECK(run_with_step(0.4, OdeInterpolant::hermite).statistics.rhs_evaluations == 2 + 20 * 10 + 5);
  // Likewise on the first step of every segment: three segments, the same steps.
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -y[0] + std::cos(2.0 * t);
  };
  std::vector<double> times;
  for (int i = 0; i <= 800; ++i) times.push_back(0.01 * i);
  const std::vector<double> breakpoints{2.5, 5.25}, y0{1.0, 1.0};
  ctol::OdeStatistics counts[2];
  for (int k = 0; k < 2; ++k) {
    const OdeOptions options{
        .relative_tolerance = 1e-8,
        .method = OdeMethod::verner7,
        .interpolant = k == 0 ? OdeInterpolant::free : OdeInterpolant::hermite};
    counts[k] = ctol::integrate_ode(2, f, 0.0, y0, times, breakpoints, {}, options);
  }
  REQUIRE(counts[0].restarts == 2);
  CHECK(counts[1].steps == counts[0].steps);
  CHECK(counts[1].rhs_evaluations == counts[0].rhs_evaluations + 3 * 5);
}

TEST_CASE("ode: Verner 7(6)'s interpolants are exact for a quintic on steps of varying length",
          "[ode][verner]") {
  // y' = s (1 - 3 t^2 + 5 t^4), s = 1 before the breakpoint tb and -1 from it on, so y is
  // 2 + P(t) and then 2 + 2 P(tb) - P(t), P = t - t^3 + t^5: the pair is exact for each piece
  // (order 7), and so is each interpolant of order 5 or more, whatever the ratio of two steps
  // (adaptive steps grow here from hinit's start). A Hermite interpolant through the step before
  // the breakpoint would be off by about 1e-2 after it.
  constexpr double tb = 0.777;
  auto f = [](double t, std::span<const double>, std::span<double> dydt) {
    dydt[0] = (t < tb ? 1.0 : -1.0) * (1.0 - 3.0 * t * t + 5.0 * t * t * t * t);
  };
  auto p = [](double t) { return t - t * t * t + t * t * t * t * t; };
  auto exact_y = [&](double t) { return t < tb ? 2.0 + p(t) : 2.0 + 2.0 * p(tb) - p(t); };
  std::vector<double> times;
  for (int i = 0; i <= 150; ++i) times.push_back(0.01 * i);
  const std::vector<double> breakpoints{tb};
  const std::vector<double> y0{2.0};
  for (const OdeInterpolant interpolant :
       {OdeInterpolant::method, OdeInterpolant::free, OdeInterpolant::hermite}) {
    OdeOptions options{.relative_tolerance = 1e-3,
                       .absolute_tolerance = 1e-3,
                       .method = OdeMethod::verner7,
                       .interpolant = interpolant};
    double worst = 0.0;
    auto observer = [&](double t, std::span<const double> y) {
      worst = std::max(worst, std::abs(y[0] - exact_y(t)));
    };
    const auto stats = ctol::integrate_ode(1, f, 0.0, y0, times, breakpoints, observer, options);
    INFO(ctol::describe(options) << ": " << stats.steps << " steps, largest error " << worst);
    CHECK(stats.steps >= 4);
    CHECK(stats.steps < 30);  // long steps: an interpolant that is not exact would show
    CHECK(worst < 1e-10);     // roundoff: the interpolants' coefficients reach 1,207 (an
                              // interpolant exact only for quartics would be off by about 1e-3)
  }
}

TEST_CASE("ode: the free and Hermite interpolants are verner7's only, and named by the registry",
          "[ode][verner]") {
  const std::vector<double> times{0.0, 1.0}, y0{1.0};
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = -y[0]; };
  for (const OdeMethod method : {OdeMethod::dop853, OdeMethod::adams}) {
    const OdeOptions options{.method = method, .interpolant = OdeInterpolant::hermite};
    CHECK_THROWS_AS(ctol::integrate_ode(1, f, 0.0, y0, times, {}, {}, options), ctol::InputError);
  }
  const OdeOptions options =
      ctol::integrator_options("verner7", nlohmann::json{{"interpolant", "free"}});
  CHECK(options.interpolant == OdeInterpolant::free);
  CHECK(ctol::describe(options) == "verner7-free");
  CHECK(ctol::integrator_options("verner7", nlohmann::json::object()).interpolant ==
        OdeInterpolant::method);
  CHECK_THROWS_AS(ctol::integrator_options("verner7", nlohmann::json{{"interpolant", "cubic"}}),
                  ctol::ParameterError);
}

TEST_CASE("ode: Verner 7(6)'s interpolants on 6 states with rejected steps", "[ode][verner]") {
  // Three forced oscillators whose forcing switches on within 0.05 s at t = 4: the step control
  // rejects steps there. The fixed-size driver (6 states) with each interpolant against a run at
  // rtol 1e-12 on the same outputs.
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    const double forcing = 1.0 + std::tanh((t - 4.0) / 0.05);
    for (int i = 0; i < 3; ++i) {
      const double w = 1.0 + i;
      dydt[2 * i] = y[2 * i + 1];
      dydt[2 * i + 1] = -w * w * y[2 * i] + forcing * std::cos(0.5 * t);
    }
  };
  std::vector<double> times;
  for (int i = 0; i <= 800; ++i) times.push_back(0.01 * i);
  const std::vector<double> y0{1.0, 0.0, 0.5, 0.0, 0.25, 0.0};
  auto run = [&](const OdeOptions& options, std::vector<double>& states) {
    states.clear();
    auto observer = [&](double, std::span<const double> y) {
      states.insert(states.end(), y.begin(), y.end());
    };
    return ctol::integrate_ode(6, f, 0.0, y0, times, {}, observer, options);
  };
  std::vector<double> reference, states;
  run({.relative_tolerance = 1e-12, .method = OdeMethod::verner7}, reference);
  double worst[3] = {0.0, 0.0, 0.0};
  ctol::OdeStatistics counts[3];
  const OdeInterpolant interpolants[3] = {OdeInterpolant::method, OdeInterpolant::free,
                                          OdeInterpolant::hermite};
  for (int k = 0; k < 3; ++k) {
    const OdeOptions options{.relative_tolerance = 1e-7,
                             .absolute_tolerance = 1e-9,
                             .method = OdeMethod::verner7,
                             .interpolant = interpolants[k]};
    const auto stats = counts[k] = run(options, states);
    REQUIRE(states.size() == reference.size());
    for (std::size_t i = 0; i < states.size(); ++i)
      worst[k] = std::max(worst[k], std::abs(states[i] - reference[i]));
    INFO(ctol::describe(options) << ": " << stats.steps << " steps, " << stats.error_test_failures
                                 << " rejected, largest deviation " << worst[k]);
    CHECK(stats.error_test_failures > 0);
    CHECK(worst[k] < 1e-5);  // the three measure 2e-8, 3e-7 and 1e-5 (the switch is 0.05 s long)
    // The interpolant changes the outputs only, not the steps.
    CHECK(stats.steps == counts[0].steps);
    CHECK(stats.error_test_failures == counts[0].error_test_failures);
  }
}
