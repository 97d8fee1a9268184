// The equal-accuracy tolerances of the explicit methods (ctol/sweep/study_integrator.hpp) hold:
// on the Fig 2 and Fig 6 runs each is at least as accurate as the figures' setting, measured as
// the work-precision data measure it (the largest deviation of the total error from a CVODE Adams
// rtol 1e-13 run, over the 12,001 outputs).
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/simulation/simulation.hpp"
#include "ctol/sweep/study_integrator.hpp"

namespace {

using namespace ctol;

struct AccuracyCase {
  Plant plant{dc8_default()};
  std::unique_ptr<Controller> controller;
  State start;
};

// Fig 2 (feedback only, speed step 100 -> 130 m/s) or Fig 6 (feedforward, printed start), with
// the printed gains, as the figures fly them.
AccuracyCase accuracy_case(bool feedforward) {
  AccuracyCase c;
  const ScaledModel& model = c.plant.model();
  if (!feedforward) {
    const auto command = std::make_shared<const NoeManeuver>(
        NoeParameters{.speed_mps = 130.0, .speed_before_mps = 100.0});
    c.controller = std::make_unique<TrackingController>(
        model, command, printed_gains_feedback_only(),
        std::make_shared<const ConstantPitchReference>(trim_level_flight(model, 130.0).theta));
    c.start = trim_level_flight(model, 100.0).state;
  } else {
    const auto command = std::make_shared<const NoeManeuver>();
    const InternalDynamics dynamics(model, command, 130.0);
    c.controller = std::make_unique<TrackingController>(
        model, command, printed_gains_with_feedforward(),
        std::make_shared<const BoundedPitchReference>(invert_picard(dynamics)));
    c.start << 0.0, 130.0 / model.g, 0.0, 0.0, 0.0227, 0.0;
  }
  return c;
}

std::vector<double> total_errors_with(const AccuracyCase& c, OdeMethod method, double rtol) {
  SimulationOptions options;
  options.duration_s = 120.0;
  options.record = SampleRecord::state;
  options.ode.method = method;
  options.ode.relative_tolerance = rtol;
  const SimulationResult r = simulate_closed_loop(c.plant, *c.controller, c.start, options);
  std::vector<double> errors;
  for (const TrajectorySample& s : r.samples) errors.push_back(total_error_m(s, c.plant.model().g));
  return errors;
}

double largest_deviation(const std::vector<double>& a, const std::vector<double>& b) {
  REQUIRE(a.size() == b.size());
  double largest = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) largest = std::max(largest, std::abs(a[i] - b[i]));
  return largest;
}

}  // namespace

TEST_CASE("equal accuracy: verner7 and dop853 at their tolerances match the figures' setting",
          "[simulation][slow]") {
  for (const bool feedforward : {false, true}) {
    CAPTURE(feedforward);
    const AccuracyCase c = accuracy_case(feedforward);
    const std::vector<double> reference = total_errors_with(c, OdeMethod::adams, 1e-13);
    const double figures =
        largest_deviation(total_errors_with(c, OdeMethod::adams, 1e-10), reference);
    const double verner7 = largest_deviation(
        total_errors_with(c, OdeMethod::verner7, verner7_equal_accuracy_rtol), reference);
    const double dop853 = largest_deviation(
        total_errors_with(c, OdeMethod::dop853, dop853_equal_accuracy_rtol), reference);
    CAPTURE(figures, verner7, dop853);
    CHECK(figures < 1e-8);  // the figures' own integration error, as docs/performance.md gives it
    CHECK(verner7 <= figures);
    CHECK(dop853 <= figures);
  }
}
