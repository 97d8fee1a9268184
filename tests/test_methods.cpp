// The methods the suite compares, as theory says they behave.
#include <cmath>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

// The registered controller `method` with `parameters`, designed on the DC-8 for `noe`, flown from
// the trim.
RunSummary run(const std::string& method, const NoeParameters& noe,
               const json& parameters = json::object()) {
  const AircraftData aircraft = dc8_default();
  const Plant plant(aircraft);
  const auto command = std::make_shared<const NoeManeuver>(noe);
  const auto controller = make_controller(
      method, {.design_model = plant.model(), .command = command, .airspeed_mps = noe.speed_mps},
      parameters);
  SimulationOptions options;
  options.duration_s = noe.duration_s;
  options.stop_at_failure = true;
  const TrimPoint trim = trim_level_flight(plant.model(), noe.speed_mps);
  return summarize(simulate_closed_loop(plant, *controller, trim.state, options), plant,
                   trim.theta);
}

const NoeParameters kPaper{.speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0};
const NoeParameters kHarder{.speed_mps = 130.0, .height_m = 500.0, .duration_s = 60.0};

}  // namespace

TEST_CASE("methods: naive inversion tracks the outputs while its pitch diverges", "[methods]") {
  // Refs 1-2: the transform with PD on x and z leaves the zero dynamics, an unstable saddle.
  for (const NoeParameters& noe : {kPaper, kHarder}) {
    const RunSummary r = run("naive_inversion", noe);
    REQUIRE(r.failure.has_value());
    CHECK(r.failure->kind == SimulationFailure::diverged);
    CHECK_THAT(r.failure->message, Catch::Contains("pitch"));
    CHECK(r.failure->time_s < 5.0);
    CHECK(r.tracking.max_total_error_m < 1e-6);  // the outputs were on their command
  }
}

TEST_CASE("methods: the paper's feedforward beats feedback only by more than 10x", "[methods]") {
  for (const NoeParameters& noe : {kPaper, kHarder}) {
    const RunSummary feedback = run("feedback_only", noe);
    const RunSummary feedforward = run("feedforward_feedback", noe);
    REQUIRE(!feedback.failure);
    REQUIRE(!feedforward.failure);
    INFO("H = " << noe.height_m << " m: feedback only " << feedback.tracking.max_total_error_m
                << " m, feedforward " << feedforward.tracking.max_total_error_m << " m");
    CHECK(feedforward.tracking.max_total_error_m * 10.0 < feedback.tracking.max_total_error_m);
  }
}

TEST_CASE("methods: the eps = 0 design loses stability at high gain on the true aircraft",
          "[methods]") {
  // The neglected coupling eps u_m feeds back through the fast loop: bounded at lambda = 2,
  // diverging at 16 (refs 3, 5: the approximation holds for slow enough closed loops only).
  const RunSummary slow = run("approximate_minimum_phase", kPaper, {{"lambda", 2.0}});
  CHECK(!slow.failure);
  CHECK(slow.tracking.max_total_error_m < 1.0);
  const RunSummary fast = run("approximate_minimum_phase", kPaper, {{"lambda", 16.0}});
  CHECK(fast.failure.has_value());
}
