// The equal-accuracy tolerances of the explicit methods (ctol/sweep/study_integrator.hpp) hold:
// on the Fig 2 and Fig 6 runs each is at least as accurate as the figures' setting, measured as
// the work-precision data measure it (the largest deviation of the total error from a CVODE Adams
// rtol 1e-13 run, over the 12,001 outputs).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/simulation/simulation.hpp"
#include "ctol/sweep/study_integrator.hpp"

// In namespace ctol rather than with a using-directive: the tests compile in unity batches, where
// ctol::Run would meet the Run of another test file.
namespace ctol {
namespace {

// Fig 2 (feedback only) or Fig 6 (feedforward) from the figures' scenario files, flown as every
// run is flown (fly), with `method` at `rtol`: the total error at every output.
std::vector<double> total_errors_with(bool feedforward, OdeMethod method, double rtol,
                                      OdeInterpolant interpolant = OdeInterpolant::method) {
  Scenario scenario =
      read_scenario_file(std::filesystem::path(CTOL_SOURCE_DIR) /
                         (feedforward ? "scenarios/fig6.json" : "scenarios/fig2.json"));
  scenario.ode.method = method;
  scenario.ode.relative_tolerance = rtol;
  scenario.ode.interpolant = interpolant;
  const Flight flight = fly(make_run(
      scenario, registered_controller(feedforward ? "feedforward_feedback" : "feedback_only")));
  REQUIRE(flight.result);
  std::vector<double> errors;
  for (const TrajectorySample& s : flight.result->samples) {
    errors.push_back(total_error_m(s, flight.plant.model().g));
  }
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
    const std::vector<double> reference = total_errors_with(feedforward, OdeMethod::adams, 1e-13);
    const double figures =
        largest_deviation(total_errors_with(feedforward, OdeMethod::adams, 1e-10), reference);
    const double verner7 = largest_deviation(
        total_errors_with(feedforward, OdeMethod::verner7, verner7_equal_accuracy_rtol), reference);
    const double dop853 = largest_deviation(
        total_errors_with(feedforward, OdeMethod::dop853, dop853_equal_accuracy_rtol), reference);
    CAPTURE(figures, verner7, dop853);
    CHECK(figures < 1e-8);  // the figures' own integration error, as docs/performance.md gives it
    CHECK(verner7 <= figures);
    CHECK(dop853 <= figures);
    if (feedforward) {
      const double free = largest_deviation(
          total_errors_with(feedforward, OdeMethod::verner7,
                            verner7_free_feedforward_equal_accuracy_rtol, OdeInterpolant::free),
          reference);
      CAPTURE(free);
      CHECK(free <= figures);
    }
  }
}

}  // namespace ctol
