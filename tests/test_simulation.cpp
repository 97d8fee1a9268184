// Closed loops of a plant under a controller, simulated with CVODE.
#include <cmath>
#include <type_traits>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;
using Catch::Matchers::Contains;

namespace {

std::shared_ptr<const PitchReference> constant_pitch(double theta) {
  return std::make_shared<const ConstantPitchReference>(theta);
}

// A dynamic controller for the tests: the paper's controls, plus two states of its own,
// s0' = 1 (a clock) and s1' = e_z (the integral of the vertical error, scaled units).
class ClockAndIntegralController final : public Controller {
 public:
  explicit ClockAndIntegralController(TrackingController inner) : inner_(std::move(inner)) {}
  std::string name() const override { return "clock_and_integral"; }
  nlohmann::json parameters() const override { return inner_.parameters(); }
  const Command& command() const override { return inner_.command(); }
  std::size_t state_size() const override { return 2; }
  std::vector<double> initial_state(double t0, const State&) const override { return {t0, 0.0}; }
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double>, std::span<double> derivative) const override {
    derivative[0] = 1.0;
    derivative[1] = plant.state[state_index::z] - command.z / inner_.model().g;
    return inner_.output(t, plant, command);
  }

 private:
  TrackingController inner_;
};

}  // namespace

// Owners hold what they use: a controller cannot be built from temporaries it would outlive.
static_assert(!std::is_constructible_v<TrackingController, ScaledModel, NoeManeuver, FeedbackGains,
                                       ConstantPitchReference>);
static_assert(!std::is_constructible_v<InternalDynamics, ScaledModel, NoeManeuver, double>);

TEST_CASE("simulation: from trim with a level command the closed loop holds for 120 s",
          "[simulation]") {
  const Plant plant(dc8_default());
  const TrimPoint trim = trim_level_flight(plant.model(), 130.0);
  const auto command = std::make_shared<const LevelFlight>(130.0);
  for (const FeedbackGains& gains :
       {printed_gains_feedback_only(), printed_gains_with_feedforward()}) {
    const TrackingController controller(plant.model(), command, gains, constant_pitch(trim.theta));
    const SimulationResult result = simulate_closed_loop(plant, controller, trim.state);
    REQUIRE(result.samples.size() == 12001);
    CHECK(result.samples.back().t == Approx(120.0));
    CHECK(tracking_metrics(result).max_total_error_m < 1e-6);
    CHECK(!result.failure);
  }
}

TEST_CASE("simulation: the demand is what eqs (25)-(26) say", "[simulation]") {
  const ScaledModel model = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>();
  const FeedbackGains gains = printed_gains_feedback_only();
  const TrackingController controller(model, command, gains, constant_pitch(0.02));
  State s;
  s << 0.3, 13.0, -0.2, 0.1, 0.05, 0.01;
  const double t = 10.0;
  const CommandPoint c = scaled(command->at(t), model.g);
  const Demand d = controller.demand(t, s);
  CHECK(d.v_x == Approx(c.x_ddot - (0.01 / 0.1) * (13.0 - c.x_dot) - (0.2 / 0.01) * (0.3 - c.x)));
  const Eigen::Vector4d k = gains.k;
  CHECK(d.v_z == Approx(c.z_ddot - k[0] * (-0.2 - c.z) - k[1] * (0.1 - c.z_dot) -
                        k[2] * (0.05 - 0.02) - k[3] * 0.01));
  // The output returns the demand beside the controls, and the controls realise it.
  const ControllerOutput out = controller.output_for(t, s);
  CHECK(out.demand.v_x == d.v_x);
  CHECK(out.demand.v_z == d.v_z);
  const Accelerations a = accelerations(model, s, controller.controls(t, s));
  CHECK(a.x_ddot == Approx(d.v_x).epsilon(1e-10));
  CHECK(a.z_ddot == Approx(d.v_z).epsilon(1e-10));
}

// A regression pin, not an independent check: the values the figures print (Fig 2 10.87 m,
// Fig 6 0.02827 m), held to the integrator's own error. At the figures' setting (CVODE Adams,
// rtol 1e-10) the total error is about 3.4e-9 m from the rtol 1e-13 reference, so a margin of
// 1e-8 m lets a change of the integration within its tolerance pass and catches any change of
// the model, the controller or the plant. The independent checks are the exact-start test below
// (result 1) and the peer reimplementation.
namespace {

// The NOE command, counting its evaluations.
class CountingCommand final : public Command {
 public:
  CommandPoint at(double t) const override {
    ++calls;
    return noe_.at(t);
  }
  std::vector<double> breakpoints() const override { return noe_.breakpoints(); }
  nlohmann::json describe() const override { return noe_.describe(); }
  mutable long calls = 0;

 private:
  NoeManeuver noe_;
};

// A pitch reference that moves (trim + 0.01 sin t rad), counting its evaluations.
class CountingPitchReference final : public PitchReference {
 public:
  explicit CountingPitchReference(double trim) : trim_(trim) {}
  PitchReferencePoint at(double t) const override {
    ++calls;
    return {trim_ + 0.01 * std::sin(t), 0.01 * std::cos(t)};
  }
  nlohmann::json describe() const override { return {{"type", "counting"}}; }
  mutable long calls = 0;

 private:
  double trim_;
};

}  // namespace

TEST_CASE(
    "simulation: the command and the pitch reference are evaluated once per right-hand "
    "side and once per output",
    "[simulation]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const auto command = std::make_shared<const CountingCommand>();
  const TrimPoint trim = trim_level_flight(model, 130.0);
  const auto reference = std::make_shared<const CountingPitchReference>(trim.theta);
  const TrackingController controller(model, command, printed_gains_feedback_only(), reference);
  for (const SampleRecord record : {SampleRecord::full, SampleRecord::state}) {
    SimulationOptions options;
    options.duration_s = 20.0;
    options.record = record;
    command->calls = reference->calls = 0;
    const SimulationResult r = simulate_closed_loop(plant, controller, trim.state, options);
    const long outputs = static_cast<long>(r.samples.size());
    CHECK(command->calls == r.statistics.rhs_evaluations + outputs);
    const long recorded = record == SampleRecord::full ? outputs : 0;
    CHECK(reference->calls == r.statistics.rhs_evaluations + recorded);
    if (record == SampleRecord::full) {
      for (std::size_t i = 0; i < r.samples.size(); i += 113) {
        CHECK(r.samples[i].pitch_reference_rad == controller.pitch_reference(r.samples[i].t));
      }
    }
  }
}

TEST_CASE("simulation: regression pin of the Fig 2 and Fig 6 max total errors", "[simulation]") {
  const AircraftData aircraft = dc8_default();
  const Plant plant(aircraft);
  const ScaledModel& model = plant.model();
  SECTION("Fig 2: feedback only, speed step 100 -> 130 m/s, printed gains") {
    const auto command = std::make_shared<const NoeManeuver>(
        NoeParameters{.speed_mps = 130.0, .speed_before_mps = 100.0});
    const TrackingController controller(model, command, printed_gains_feedback_only(),
                                        constant_pitch(trim_level_flight(model, 130.0).theta));
    const SimulationResult r =
        simulate_closed_loop(plant, controller, trim_level_flight(model, 100.0).state);
    CHECK(tracking_metrics(r).max_total_error_m == Approx(10.867863611246698).margin(1e-8));
  }
  SECTION("Fig 6: feedforward + feedback from the printed initial state") {
    const auto command = std::make_shared<const NoeManeuver>();
    const InternalDynamics dynamics(model, command, 130.0);
    const TrackingController controller(
        model, command, printed_gains_with_feedforward(),
        std::make_shared<const BoundedPitchReference>(invert_picard(dynamics)));
    State start;
    start << 0.0, 130.0 / model.g, 0.0, 0.0, 0.0227, 0.0;
    const SimulationResult r = simulate_closed_loop(plant, controller, start);
    CHECK(tracking_metrics(r).max_total_error_m == Approx(0.028272566055583707).margin(1e-8));
  }
}

TEST_CASE("simulation: from the exact initial state the feedforward loop tracks to 1e-4 m",
          "[simulation]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, command, 130.0);
  const auto feedforward = std::make_shared<const BoundedPitchReference>(invert_picard(dynamics));
  const TrackingController controller(model, command, printed_gains_with_feedforward(),
                                      feedforward);
  const PitchReferencePoint eta = feedforward->at(0.0);
  State start;
  start << 0.0, 130.0 / model.g, 0.0, 0.0, eta.theta, eta.theta_dot;
  const SimulationResult result = simulate_closed_loop(plant, controller, start);
  const TrackingMetrics m = tracking_metrics(result);
  INFO("max total error " << m.max_total_error_m << " m");
  CHECK(m.max_total_error_m < 1e-4);
  // The pitch follows theta* too: exact tracking means the internal state is eta_s(t); the
  // metric measures it against the controller's own reference.
  double worst = 0.0;
  for (const TrajectorySample& s : result.samples) {
    worst = std::max(worst, std::abs(s.state[state_index::theta] - feedforward->at(s.t).theta));
  }
  CHECK(worst < 1e-6);
  CHECK(m.max_pitch_deviation_rad == Approx(worst).margin(1e-15));
}

TEST_CASE("simulation: a dynamic controller's state is integrated with the plant's",
          "[simulation]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const auto command = std::make_shared<const NoeManeuver>();
  const ClockAndIntegralController controller(
      TrackingController(model, command, printed_gains_with_feedforward(),
                         constant_pitch(trim_level_flight(model, 130.0).theta)));
  SimulationOptions options;
  options.duration_s = 20.0;
  options.start_s = 1.5;
  const SimulationResult r =
      simulate_closed_loop(plant, controller, trim_level_flight(model, 130.0).state, options);
  REQUIRE(r.samples.back().controller_state.size() == 2);
  CHECK(r.samples.back().controller_state[0] == Approx(21.5).epsilon(1e-9));
  // The integral of e_z against the trapezoid rule on the samples (0.01 s, smooth e_z).
  double trapezoid = 0.0;
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    trapezoid += 0.5 * (error_z_m(r.samples[i], r.g) + error_z_m(r.samples[i - 1], r.g)) / r.g *
                 (r.samples[i].t - r.samples[i - 1].t);
  }
  CHECK(std::abs(trapezoid) > 1e-3);  // the manoeuvre leaves an error to integrate
  CHECK(r.samples.back().controller_state[1] == Approx(trapezoid).epsilon(1e-4));
  // A dynamic controller has no static controls().
  CHECK_THROWS_AS(controller.controls(0.0, r.samples[0].state), InputError);
}

TEST_CASE("simulation: divergence stops the run with when and why", "[simulation]") {
  const Plant plant(dc8_default());
  const TrimPoint trim = trim_level_flight(plant.model(), 130.0);
  const auto command = std::make_shared<const LevelFlight>(130.0);
  FeedbackGains unstable = printed_gains_with_feedforward();
  unstable.k = Eigen::Vector4d(-2.0, -5.0, -20.0, 0.0);  // too weak for the saddle
  const TrackingController controller(plant.model(), command, unstable, constant_pitch(trim.theta));
  State start = trim.state;
  start[state_index::theta] += 0.01;
  REQUIRE_THROWS_AS(simulate_closed_loop(plant, controller, start), SimulationError);
  REQUIRE_THROWS_WITH(simulate_closed_loop(plant, controller, start),
                      Contains("t = ") && Contains("state"));
  try {
    simulate_closed_loop(plant, controller, start);
  } catch (const SimulationError& e) {
    CHECK(e.kind() == SimulationFailure::diverged);
    REQUIRE(e.time_s().has_value());
    CHECK(*e.time_s() > 0.0);
  }
  SECTION("with stop_at_failure the run ends there and says so") {
    SimulationOptions options;
    options.stop_at_failure = true;
    const SimulationResult r = simulate_closed_loop(plant, controller, start, options);
    REQUIRE(r.failure.has_value());
    CHECK(r.failure->kind == SimulationFailure::diverged);
    CHECK(r.failure->time_s > 0.0);
    CHECK(r.failure->time_s < 120.0);
    CHECK_THAT(r.failure->message, Contains("diverged"));
    REQUIRE(!r.samples.empty());
    CHECK(r.samples.back().t < r.failure->time_s);
  }
}

TEST_CASE("simulation: bad options are input errors", "[simulation]") {
  const Plant plant(dc8_default());
  const TrimPoint trim = trim_level_flight(plant.model(), 130.0);
  const auto command = std::make_shared<const LevelFlight>(130.0);
  const TrackingController controller(plant.model(), command, printed_gains_with_feedforward(),
                                      constant_pitch(trim.theta));
  SimulationOptions options;
  options.duration_s = -1.0;
  CHECK_THROWS_AS(simulate_closed_loop(plant, controller, trim.state, options), InputError);
  State bad = trim.state;
  bad[0] = NAN;
  CHECK_THROWS_AS(simulate_closed_loop(plant, controller, bad), InputError);
  FeedbackGains gains = printed_gains_with_feedforward();
  gains.eps1 = 0.0;
  CHECK_THROWS_AS(TrackingController(plant.model(), command, gains, constant_pitch(trim.theta)),
                  InputError);
  CHECK_THROWS_AS(TrackingController(plant.model(), nullptr, gains, constant_pitch(trim.theta)),
                  InputError);
}

TEST_CASE("simulation: the printed and the exact initial states of Fig 6, the total error",
          "[simulation]") {
  const double g = 9.80665;
  const State printed = paper_initial_state(130.0, g);
  CHECK(printed[state_index::x_dot] == 130.0 / g);
  CHECK(printed[state_index::theta] == kPaperInitialPitchRad);
  CHECK(printed[state_index::theta_dot] == 0.0);
  // Only pitch and pitch rate move to the reference at t = 0.
  const State exact = exact_initial_state(printed, ConstantPitchReference(0.03));
  CHECK(exact[state_index::theta] == 0.03);
  CHECK(exact[state_index::theta_dot] == 0.0);
  for (int i : {state_index::x, state_index::x_dot, state_index::z, state_index::z_dot}) {
    CHECK(exact[i] == printed[i]);
  }
  TrajectorySample sample;
  sample.state = printed;
  sample.state[state_index::x] = 3.0 / g;
  sample.state[state_index::z] = 4.0 / g;
  CHECK(total_error_m(sample, g) == Approx(5.0).epsilon(1e-15));
}

namespace {

void check_same_summary(const RunSummary& a, const RunSummary& b) {
  CHECK(a.tracking.max_total_error_m == b.tracking.max_total_error_m);
  CHECK(a.tracking.rms_total_error_m == b.tracking.rms_total_error_m);
  CHECK(a.tracking.max_abs_ex_m == b.tracking.max_abs_ex_m);
  CHECK(a.tracking.max_abs_ez_m == b.tracking.max_abs_ez_m);
  CHECK(a.tracking.time_of_max_total_error_s == b.tracking.time_of_max_total_error_s);
  CHECK(a.tracking.max_abs_ux == b.tracking.max_abs_ux);
  CHECK(a.tracking.max_abs_um == b.tracking.max_abs_um);
  CHECK(a.tracking.max_pitch_deviation_rad == b.tracking.max_pitch_deviation_rad);
  CHECK(a.simulated_s == b.simulated_s);
  REQUIRE(a.actuators.has_value() == b.actuators.has_value());
  if (a.actuators) CHECK(to_json(*a.actuators) == to_json(*b.actuators));
  REQUIRE(a.failure.has_value() == b.failure.has_value());
  if (a.failure) CHECK(to_json(*a.failure) == to_json(*b.failure));
}

}  // namespace

TEST_CASE("simulation: simulate_summary gives summarize()'s numbers without keeping the samples",
          "[simulation]") {
  const Plant limited(dc8_default(), Actuators{ActuatorMode::limited, dc8_actuator_limits(), true});
  const TrimPoint trim = trim_level_flight(limited.model(), 130.0);
  const auto command = std::make_shared<const NoeManeuver>();
  SimulationOptions options;
  options.duration_s = 60.0;
  options.stop_at_failure = true;
  SECTION("a run on limited actuators with lags") {
    const TrackingController controller(limited.model(), command, printed_gains_feedback_only(),
                                        constant_pitch(trim.theta));
    const SimulationResult kept = simulate_closed_loop(limited, controller, trim.state, options);
    REQUIRE(!kept.failure);
    const RunSummary summary = summarize(kept, limited, trim.theta);
    REQUIRE(summary.actuators.has_value());
    CHECK(summary.actuators->peak_elevator_rate_radps > 0.0);
    check_same_summary(simulate_summary(limited, controller, trim.state, options, trim.theta),
                       summary);
  }
  SECTION("a run that diverges, and a dynamic controller") {
    FeedbackGains unstable = printed_gains_with_feedforward();
    unstable.k = Eigen::Vector4d(-2.0, -5.0, -20.0, 0.0);
    const Plant reported(dc8_default(), Actuators{ActuatorMode::ideal, dc8_actuator_limits()});
    const ClockAndIntegralController controller(
        TrackingController(reported.model(), std::make_shared<const LevelFlight>(130.0), unstable,
                           constant_pitch(trim.theta)));
    State start = trim.state;
    start[state_index::theta] += 0.01;
    options.duration_s = 120.0;
    const SimulationResult kept = simulate_closed_loop(reported, controller, start, options);
    REQUIRE(kept.failure.has_value());
    check_same_summary(simulate_summary(reported, controller, start, options, trim.theta),
                       summarize(kept, reported, trim.theta));
  }
  SECTION("the summary needs the full samples") {
    const TrackingController controller(limited.model(), command, printed_gains_feedback_only(),
                                        constant_pitch(trim.theta));
    options.record = SampleRecord::state;
    CHECK_THROWS_AS(simulate_summary(limited, controller, trim.state, options, trim.theta),
                    InputError);
  }
}

TEST_CASE("simulation: SampleRecord::state keeps the same states and commands, and no controls",
          "[simulation]") {
  const Plant plant(dc8_default());
  const TrimPoint trim = trim_level_flight(plant.model(), 100.0);
  const auto command = std::make_shared<const NoeManeuver>(
      NoeParameters{.speed_mps = 130.0, .speed_before_mps = 100.0});
  const TrackingController controller(plant.model(), command, printed_gains_feedback_only(),
                                      constant_pitch(trim.theta));
  SimulationOptions options;
  options.duration_s = 20.0;
  const SimulationResult full = simulate_closed_loop(plant, controller, trim.state, options);
  options.record = SampleRecord::state;
  const SimulationResult lean = simulate_closed_loop(plant, controller, trim.state, options);
  REQUIRE(lean.samples.size() == full.samples.size());
  for (std::size_t i = 0; i < full.samples.size(); i += 97) {
    INFO(i);
    CHECK(lean.samples[i].t == full.samples[i].t);
    CHECK(lean.samples[i].state == full.samples[i].state);
    CHECK(total_error_m(lean.samples[i], plant.model().g) ==
          total_error_m(full.samples[i], plant.model().g));
    CHECK(std::isnan(lean.samples[i].controls.u_x));
    CHECK(std::isnan(lean.samples[i].elevator_rad));
    CHECK(std::isfinite(full.samples[i].controls.u_x));
  }
  CHECK(lean.statistics.rhs_evaluations == full.statistics.rhs_evaluations);
}
