// The plant: the true aircraft with its actuators, and the elevator angle behind a moment.
#include <cmath>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;

namespace {

constexpr double kDegree = 3.14159265358979323846 / 180.0;

State manoeuvre_state() {
  State s;
  s << 120.0, 130.0 / 9.80665, 4.0, 0.45, 0.06, 0.01;
  return s;
}

Actuators limited(bool dynamics = false) {
  return {ActuatorMode::limited, dc8_actuator_limits(), dynamics};
}

// Commands constant controls, with a step at t = 0.5 s (a breakpoint).
class StepController final : public StaticController {
 public:
  StepController(Controls before, Controls after)
      : before_(before), after_(after), command_(std::make_shared<LevelFlight>(130.0)) {}
  ControllerOutput output(double t, const Measurement&, const CommandPoint&) const override {
    return {t >= 0.5 ? after_ : before_, {}};
  }
  std::string name() const override { return "step"; }
  nlohmann::json parameters() const override { return {}; }
  const Command& command() const override { return *command_; }
  std::vector<double> breakpoints() const override { return {0.5}; }

 private:
  Controls before_, after_;
  std::shared_ptr<const Command> command_;
};

}  // namespace

TEST_CASE("plant: the DC-8 limits are the sourced ones", "[plant]") {
  const ActuatorLimits l = dc8_actuator_limits();
  // 4 x 18,000 lbf, 80 % at Mach 0.38, over 86,182.55 kg x g.
  CHECK(l.thrust_to_weight_max == Approx(0.8 * 4 * 18000 * 4.4482216152605 / (86182.55 * 9.80665)));
  CHECK(l.thrust_to_weight_max == Approx(0.3032).margin(5e-4));
  CHECK(l.elevator_max_rad == Approx(25.0 * kDegree));
  CHECK_NOTHROW(validate(l));
  ActuatorLimits bad = l;
  bad.thrust_to_weight_max = 0.0;
  CHECK_THROWS_WITH(validate(bad), Catch::Contains("thrust_to_weight_max"));
  bad = l;
  bad.elevator_max_rad = -0.1;
  // Named as an aircraft file and a scenario name it, in degrees.
  CHECK_THROWS_WITH(validate(bad), Catch::Contains("actuators.elevator_max_deg: -5.72958 deg"));
  bad = l;
  bad.thrust_to_weight_min = 0.5;
  CHECK_THROWS_WITH(validate(bad), Catch::Contains("thrust_to_weight_min"));
  CHECK_THROWS_AS(actuator_mode_from_string("saturated"), InputError);
  CHECK(actuator_mode_from_string("limited") == ActuatorMode::limited);
}

TEST_CASE("plant: the elevator angle makes the moment, and with it the model's lift", "[plant]") {
  const AircraftData a = dc8_default();
  const Plant plant(a);
  const ScaledModel& m = plant.model();
  const State s = manoeuvre_state();
  const FlightPath p = flight_path(s);
  for (const Controls u : {Controls{0.11, 0.02}, Controls{0.3, -0.5}, Controls{0.05, 1.2}}) {
    const double delta_e = plant.elevator_deflection(s, u);
    // Physical lift L = q S (CL0 + CL_alpha alpha + CL_de delta_e) against the model's (9): they
    // differ only by the printed sign of K1 T sin(alpha) in eq (4) (docs/reconstruction.md,
    // deviation 2), which after the elimination is 2 K1/(1 + K1) u_x sin(alpha) in units of m g.
    const double V = m.g * p.v;
    const double q = 0.5 * a.air_density_kgpm3.value * V * V;
    const double physical =
        q * a.wing_area_m2.value *
        (a.CL0.value + a.CL_alpha.value * p.alpha + a.CL_delta_e.value * delta_e) /
        (a.mass_kg.value * m.g);
    const double model_lift = lift(m, p, s[state_index::theta_dot], u);
    INFO("u = (" << u.u_x << ", " << u.u_m << "), delta_e = " << delta_e / kDegree << " deg");
    CHECK(physical - model_lift ==
          Approx(2.0 * m.K1 / (1.0 + m.K1) * u.u_x * p.sin_alpha).margin(1e-13));
  }
}

TEST_CASE("plant: at level trim the elevator holds Cm = 0 with no rates", "[plant]") {
  const AircraftData a = dc8_default();
  const Plant plant(a);
  const TrimPoint trim = trim_level_flight(plant.model(), 130.0);
  const double delta_e = plant.elevator_deflection(trim.state, trim.controls);
  CHECK(delta_e ==
        Approx(-(a.Cm0.value + a.Cm_alpha.value * trim.theta) / a.Cm_delta_e.value).margin(1e-12));
}

TEST_CASE("plant: ideal actuators pass the controls through, limited ones saturate", "[plant]") {
  const State s = manoeuvre_state();
  const Controls big{1.0, 8.0};
  const Plant ideal(dc8_default());
  const Controls through = ideal.applied_controls(measure(s), big, {}, {});
  CHECK(through.u_x == big.u_x);
  CHECK(through.u_m == big.u_m);
  const Plant plant(dc8_default(), limited());
  const ActuatorLimits l = dc8_actuator_limits();
  const Controls applied = plant.applied_controls(measure(s), big, {}, {});
  CHECK(applied.u_x == l.thrust_to_weight_max);
  CHECK(plant.elevator_deflection(s, applied) == Approx(-l.elevator_max_rad).margin(1e-12));
  const Controls negative = plant.applied_controls(measure(s), {-0.5, -8.0}, {}, {});
  CHECK(negative.u_x == l.thrust_to_weight_min);
  CHECK(plant.elevator_deflection(s, negative) == Approx(l.elevator_max_rad).margin(1e-12));
  // Within the limits nothing changes.
  const Controls modest{0.2, 0.05};
  const Controls same = plant.applied_controls(measure(s), modest, {}, {});
  CHECK(same.u_x == modest.u_x);
  CHECK(same.u_m == modest.u_m);
  // within_limits says which: by the limits alone, whatever the mode.
  CHECK(plant.within_limits(measure(s), modest));
  CHECK(!plant.within_limits(measure(s), big));
  CHECK(!plant.within_limits(measure(s), {0.2, -8.0}));  // thrust within, elevator beyond
  CHECK(!plant.within_limits(measure(s), {1.0, 0.05}));  // thrust beyond
  CHECK(Plant(dc8_default(), Actuators{ActuatorMode::ideal, l}).within_limits(measure(s), modest));
  CHECK(!Plant(scale(dc8_default())).within_limits(measure(s), modest));  // no elevator known
  // A plant known only by its scaled model has no elevator angle and cannot be limited.
  CHECK(std::isnan(Plant(scale(dc8_default())).elevator_deflection(s, modest)));
  CHECK_THROWS_AS(Plant(scale(dc8_default()), limited()), InputError);
}

TEST_CASE("plant: engine lag and elevator rate limit follow their closed forms", "[plant]") {
  const Plant plant(dc8_default(), limited(true));
  REQUIRE(plant.actuator_state_size() == 2);
  const ActuatorLimits l = dc8_actuator_limits();
  const TrimPoint trim = trim_level_flight(plant.model(), 130.0);
  // Thrust steps from 0.1 to 0.25 at 0.5 s; the moment asks for a large elevator change.
  const StepController controller({0.1, 0.0}, {0.25, -0.6});
  SimulationOptions options;
  options.duration_s = 2.0;
  options.output_step_s = 0.005;
  const SimulationResult r = simulate_closed_loop(plant, controller, trim.state, options);
  double worst_thrust = 0.0, fastest = 0.0;
  for (std::size_t i = 1; i < r.samples.size(); ++i) {
    const TrajectorySample& s = r.samples[i];
    const double expected =
        s.t < 0.5 ? 0.1 : 0.25 - 0.15 * std::exp(-(s.t - 0.5) / l.engine_time_constant_s);
    worst_thrust = std::max(worst_thrust, std::abs(s.controls.u_x - expected));
    const double rate =
        std::abs(s.elevator_rad - r.samples[i - 1].elevator_rad) / (s.t - r.samples[i - 1].t);
    fastest = std::max(fastest, rate);
  }
  CHECK(worst_thrust < 1e-8);
  // The step asks for tens of degrees at once: the servo moves at its rate limit.
  CHECK(fastest <= l.elevator_rate_max_radps * (1.0 + 1e-6));
  CHECK(fastest >= l.elevator_rate_max_radps * 0.999);
}

TEST_CASE("plant: a limited run stays within the limits at every sample", "[plant]") {
  // The feedback-only Fig 2 case asks for T/W of about 13 at the start: far beyond a DC-8.
  const AircraftData aircraft = dc8_default();
  const ScaledModel model = scale(aircraft);
  const auto command = std::make_shared<const NoeManeuver>(
      NoeParameters{.speed_mps = 130.0, .speed_before_mps = 100.0});
  const TrackingController controller(
      model, command, printed_gains_feedback_only(),
      std::make_shared<const ConstantPitchReference>(trim_level_flight(model, 130.0).theta));
  const ActuatorLimits l = dc8_actuator_limits();
  SimulationOptions options;
  options.duration_s = 20.0;
  options.stop_at_failure = true;
  const State start = trim_level_flight(model, 100.0).state;
  const SimulationResult ideal = simulate_closed_loop(Plant(aircraft), controller, start, options);
  const ActuatorReport asked = actuator_report(ideal, l);
  CHECK(asked.peak_thrust_to_weight > 5.0);
  CHECK(!asked.feasible);
  CHECK(asked.seconds_thrust_above_max > 0.0);
  const SimulationResult r =
      simulate_closed_loop(Plant(aircraft, limited()), controller, start, options);
  REQUIRE(!r.samples.empty());
  for (const TrajectorySample& s : r.samples) {
    CHECK(s.controls.u_x <= l.thrust_to_weight_max);
    CHECK(s.controls.u_x >= l.thrust_to_weight_min);
    CHECK(std::abs(s.elevator_rad) <= l.elevator_max_rad * (1.0 + 1e-12));
  }
  const ActuatorReport report = actuator_report(r, l);
  CHECK(report.peak_thrust_to_weight <= l.thrust_to_weight_max);
  CHECK(!report.feasible);  // the controller still asked for more than the actuators give
}

TEST_CASE("plant: a plant other than the design model is what the run integrates", "[plant]") {
  // The controller is designed on the DC-8; the plant has 10 % more lift slope. From the same
  // trim the command keeps, the plant's different trim makes the design model's feedback work.
  AircraftData other = dc8_default();
  other.CL_alpha.value *= 1.1;
  const ScaledModel design = scale(dc8_default());
  const auto command = std::make_shared<const LevelFlight>(130.0);
  const TrackingController controller(
      design, command, printed_gains_with_feedforward(),
      std::make_shared<const ConstantPitchReference>(trim_level_flight(design, 130.0).theta));
  SimulationOptions options;
  options.duration_s = 30.0;
  const State start = trim_level_flight(design, 130.0).state;
  const double same =
      tracking_metrics(simulate_closed_loop(Plant(dc8_default()), controller, start, options))
          .max_total_error_m;
  const double mismatched =
      tracking_metrics(simulate_closed_loop(Plant(other), controller, start, options))
          .max_total_error_m;
  CHECK(same < 1e-6);
  CHECK(mismatched > 1e-3);
}

TEST_CASE("plant: a model with printed equation slips is refused", "[plant]") {
  ScaledModel slipped = scale(dc8_default());
  slipped.slips = parse_slips("k2_13");
  CHECK_THROWS_AS(Plant(slipped), InputError);
  CHECK_THROWS_WITH(Plant(slipped), Catch::Contains("k2_13") && Catch::Contains("controller-side"));
  CHECK_NOTHROW(Plant(scale(dc8_default())));
  CHECK_FALSE(Plant(dc8_default()).model().slips.any());
}
