// Flight-envelope specifications: strict reading, the flight quantities of a sample, margins
// with their worst times, and the verdict on a closed-loop run.
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/analysis/flight_quantities.hpp"
#include "ctol/analysis/specification.hpp"
#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/control_transform.hpp"
#include "ctol/model/trim.hpp"

using namespace ctol;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

constexpr double deg = 180.0 / std::numbers::pi;

std::string error_of(const nlohmann::json& document) {
  try {
    specification_from_json(document);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

// A level sample of the plant at 130 m/s with pitch theta (so alpha = theta), thrust u_x and
// the moment that gives elevator angle delta_e; the command at the origin of x, z offset by
// `error_z_m` below the aircraft.
TrajectorySample sample_at(const Plant& plant, double t, double theta, double u_x, double delta_e,
                           double error_z_m) {
  const ScaledModel& model = plant.model();
  TrajectorySample s;
  s.t = t;
  s.state << 0.0, 130.0 / model.g, error_z_m / model.g, 0.0, theta, 0.0;
  ElevatorMap map(*plant.aircraft());
  s.controls = {u_x, map.pitch_acceleration_for(model, measure(s.state), u_x, delta_e)};
  s.commanded = s.controls;
  s.elevator_rad = plant.elevator_deflection(s.state, s.controls);
  return s;
}

}  // namespace

TEST_CASE("specification: read strictly, every fault named by its JSON path", "[specification]") {
  const nlohmann::json good = {
      {"description", "transport limits"},
      {"max_total_error_m", 5.0},
      {"settled_error", {{"after_s", 30.0}, {"max_total_error_m", 0.5}}},
      {"angle_of_attack_deg", {{"min", -4.0}, {"max", 14.0}, {"source", "assumed"}}},
      {"normal_load_factor_g", {{"min", -1.0}, {"max", 2.5}, {"source", "14 CFR 25.337"}}},
      {"pitch_deg", {{"max", 25}}},
      {"thrust_to_weight", {{"min", 0.0}, {"max", 0.3}}},
      {"elevator_deg", {{"min", -20.0}, {"max", 20.0}}},
      {"elevator_rate_degps", {{"min", -40.0}, {"max", 40.0}}},
      {"height_above_ground_m", {{"min", 10.0}}}};
  const Specification spec = specification_from_json(good);
  CHECK(*spec.height_above_ground_m->min == 10.0);
  CHECK(*spec.max_total_error_m == 5.0);
  CHECK(spec.settled_error->after_s == 30.0);
  CHECK(*spec.angle_of_attack_deg->max == 14.0);
  CHECK(spec.normal_load_factor_g->source == "14 CFR 25.337");
  CHECK(!spec.pitch_deg->min);
  CHECK(*spec.pitch_deg->max == 25.0);
  // Written back, it reads to the same document.
  CHECK(to_json(specification_from_json(to_json(spec))) == to_json(spec));
  CHECK(to_json(spec)["pitch_deg"] == nlohmann::json{{"max", 25.0}});

  auto with = [&good](const std::string& pointer, const nlohmann::json& value) {
    nlohmann::json d = good;
    d[nlohmann::json::json_pointer(pointer)] = value;
    return d;
  };
  CHECK_THAT(error_of(with("/stall_deg", 12.0)), StartsWith("spec.stall_deg: unknown key"));
  CHECK_THAT(error_of(with("/angle_of_attack_deg/max", "14")),
             StartsWith("spec.angle_of_attack_deg.max: must be a number"));
  CHECK_THAT(error_of(with("/angle_of_attack_deg/max", 140.0)),
             StartsWith("spec.angle_of_attack_deg.max = 140: must be at least -90 and at most 90"));
  CHECK_THAT(error_of(with("/angle_of_attack_deg/maximum", 10.0)),
             StartsWith("spec.angle_of_attack_deg.maximum: unknown key"));
  CHECK_THAT(error_of(with("/normal_load_factor_g/min", 3.0)),
             StartsWith("spec.normal_load_factor_g: min 3 must be below max 2.5"));
  CHECK_THAT(error_of(with("/normal_load_factor_g/source", 25.337)),
             StartsWith("spec.normal_load_factor_g.source: must be a string"));
  CHECK_THAT(error_of(with("/pitch_deg", nlohmann::json::object())),
             StartsWith("spec.pitch_deg: needs 'min', 'max' or both"));
  CHECK_THAT(error_of(with("/pitch_deg", 25.0)), StartsWith("spec.pitch_deg: must be an object"));
  CHECK_THAT(error_of(with("/max_total_error_m", 0.0)),
             StartsWith("spec.max_total_error_m = 0: must be above 0 and at most 1000000"));
  // Which end of a range is allowed is said: 0 is refused here, and so is -1.
  CHECK(error_of(with("/max_total_error_m", -1.0)) ==
        "spec.max_total_error_m = -1: must be above 0 and at most 1000000");
  CHECK(error_of(with("/settled_error/max_total_error_m", 2e6)) ==
        "spec.settled_error.max_total_error_m = 2000000: must be above 0 and at most 1000000");
  CHECK(error_of(with("/settled_error/after_s", -1.0)) ==
        "spec.settled_error.after_s = -1: must be at least 0 and at most 1000000");
  CHECK_THAT(error_of(with("/max_total_error_m", true)),
             StartsWith("spec.max_total_error_m: must be a number"));
  CHECK_THAT(error_of(with("/thrust_to_weight/min", -0.1)),
             StartsWith("spec.thrust_to_weight.min = -0.1: must be at least 0 and at most 10"));
  nlohmann::json no_time = good;
  no_time["settled_error"].erase("after_s");
  CHECK_THAT(error_of(no_time), StartsWith("spec.settled_error.after_s: missing"));
  CHECK_THAT(error_of(nlohmann::json::array()), StartsWith("spec: must be an object"));
  // The path of the document itself is the caller's.
  CHECK_THROWS_WITH(specification_from_json(with("/pitch_deg/min", 100.0), "scenario.spec"),
                    StartsWith("scenario.spec.pitch_deg.min = 100"));
}

TEST_CASE("specification: an unknown verdict name is quoted short and escaped", "[specification]") {
  std::string name(100000, 'v');
  name.push_back('\x1b');  // not string + "\x1b": GCC 12 warns falsely on it (-Warray-bounds)
  try {
    verdict_from_string(name);
    FAIL("accepted");
  } catch (const InputError& e) {
    const std::string message = e.what();
    CHECK_THAT(message, StartsWith("unknown verdict 'vvvv") && Contains("\\x1b' (100001 bytes)"));
    CHECK(message.size() < 300);
  }
}

TEST_CASE("specification: the verdicts by name, and the failure classes of a run",
          "[specification]") {
  for (Verdict v : all_verdicts()) CHECK(verdict_from_string(to_string(v)) == v);
  CHECK_THROWS_WITH(verdict_from_string("ok"), Contains("known: pass, fail, diverged"));
  CHECK(verdict_of(SimulationFailure::diverged) == Verdict::diverged);
  CHECK(verdict_of(SimulationFailure::integrator) == Verdict::diverged);
  CHECK(verdict_of(SimulationFailure::transform_infeasible) == Verdict::transform_infeasible);
  CHECK(!is_failure_class(Verdict::pass));
  CHECK(!is_failure_class(Verdict::fail));
  CHECK(is_failure_class(Verdict::controller_error));
  const SpecificationEvaluation e =
      evaluation_without_run(Verdict::inversion_failed, "the updates grow");
  CHECK(e.verdict == Verdict::inversion_failed);
  CHECK(e.margins.empty());
  CHECK(e.worst() == nullptr);
  CHECK(to_json(e)["verdict"] == "inversion_failed");
  CHECK_THROWS_AS(evaluation_without_run(Verdict::pass, ""), InputError);
}

TEST_CASE("flight quantities: load factor 1 in level trim, 1 + V q/g in a steady pull-up",
          "[specification]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const TrimPoint trim = trim_level_flight(model, 130.0);
  TrajectorySample level;
  level.state = trim.state;
  level.controls = trim.controls;
  const FlightQuantities q = flight_quantities(plant, level);
  CHECK(q.airspeed_mps == Approx(130.0).epsilon(1e-14));
  CHECK(q.angle_of_attack_rad == Approx(trim.theta).epsilon(1e-14));
  CHECK(q.flight_path_angle_rad == 0.0);
  CHECK(q.path_load_factor_g == Approx(1.0).epsilon(1e-12));
  // Along the body's normal the aerodynamic force carries cos(alpha) of the weight; the thrust,
  // tilted by alpha, the rest.
  CHECK(q.load_factor_g == Approx(std::cos(trim.theta)).epsilon(1e-12));
  CHECK(q.elevator_rad == Approx(plant.elevator_deflection(trim.state, trim.controls)));

  SECTION("a steady pull-up through the horizontal at q = 0.05 rad/s") {
    const double pitch_rate = 0.05;
    TrajectorySample pull = level;
    pull.state[state_index::theta] = 0.06;  // alpha = theta at gamma = 0
    pull.state[state_index::theta_dot] = pitch_rate;
    // Controls for V' = 0 and V gamma' = V q: x'' = 0, z'' = v q (gamma = 0).
    const double v = trim.state[state_index::x_dot];
    pull.controls = transform_controls(model, pull.state, Demand{0.0, v * pitch_rate});
    const FlightQuantities p = flight_quantities(plant, pull);
    const double expected = 1.0 + 130.0 * pitch_rate / model.g;
    CHECK(p.path_load_factor_g == Approx(expected).epsilon(1e-10));
    CHECK(p.load_factor_g == Approx(expected * std::cos(0.06)).epsilon(1e-10));
  }
  SECTION("off the horizontal: n_path = cos(gamma) + V gamma'/g from eqs (6)-(7)") {
    TrajectorySample climb = level;
    climb.state << 0.0, 12.0, 0.0, 2.0, 0.25, 0.03;
    climb.controls = {0.2, 0.1};
    const FlightQuantities c = flight_quantities(plant, climb);
    const Accelerations a = accelerations(model, climb.state, climb.controls);
    const double xd = climb.state[1], zd = climb.state[3], v2 = xd * xd + zd * zd;
    const double gamma_dot = (xd * a.z_ddot - zd * a.x_ddot) / v2;
    CHECK(c.path_load_factor_g ==
          Approx(std::cos(c.flight_path_angle_rad) + std::sqrt(v2) * gamma_dot).epsilon(1e-12));
    CHECK(c.angle_of_attack_rad == Approx(0.25 - std::atan2(2.0, 12.0)).epsilon(1e-14));
  }
}

TEST_CASE("specification: an elevator at its travel to round-off is at its travel, not beyond it",
          "[specification]") {
  const Plant plant(dc8_default());
  SimulationResult r;
  r.g = plant.model().g;
  r.output_step_s = 1.0;
  // The elevator comes back from the acting moment through the elevator map and its inverse, so
  // a saturated one reads its travel give or take 1e-14 deg; 1e-6 deg beyond is beyond.
  const double delta[] = {-15.0 - 5e-15, 15.0 + 5e-15, 0.0, 15.0 + 1e-6};
  for (int i = 0; i < 4; ++i) {
    r.samples.push_back(sample_at(plant, i, 0.02, 0.1, delta[i] / deg, 0.0));
  }
  Specification spec;
  spec.elevator_deg = RangeLimit{-15.0, 15.0, ""};
  SpecificationEvaluation e = evaluate(spec, r, plant);
  REQUIRE(e.margins.size() == 2);
  CHECK(e.margins[0].margin == Approx(0.0).margin(1e-12));
  CHECK(e.margins[1].margin == Approx(-1e-6).margin(1e-9));
  r.samples.pop_back();
  e = evaluate(spec, r, plant);
  CHECK(e.margins[0].margin == 0.0);
  CHECK(e.margins[1].margin == 0.0);
  CHECK(e.verdict == Verdict::pass);
}

TEST_CASE("specification: margins and worst times on a run of known values", "[specification]") {
  const Plant plant(dc8_default());
  SimulationResult r;
  r.g = plant.model().g;
  r.output_step_s = 1.0;
  // t:      0     1     2     3     4
  // alpha:  2     5     9     3    -1  deg
  // u_x:   0.10  0.25  0.15  0.05  0.12
  // delta: -1    -4    -6    -2     0  deg (rate -3, -2, 4, 2 deg/s)
  // e_z:    0.5   2.0  -3.5   1.0   0.25 m
  const double alpha[] = {2, 5, 9, 3, -1}, thrust[] = {0.10, 0.25, 0.15, 0.05, 0.12},
               delta[] = {-1, -4, -6, -2, 0}, ez[] = {0.5, 2.0, -3.5, 1.0, 0.25};
  for (int i = 0; i < 5; ++i) {
    r.samples.push_back(sample_at(plant, i, alpha[i] / deg, thrust[i], delta[i] / deg, ez[i]));
  }
  Specification spec;
  spec.max_total_error_m = 3.0;
  spec.settled_error = SettledErrorLimit{2.5, 0.5};
  spec.angle_of_attack_deg = RangeLimit{0.0, 10.0, "assumed"};
  spec.thrust_to_weight = RangeLimit{0.08, std::nullopt, ""};
  spec.elevator_deg = RangeLimit{-5.0, 5.0, ""};
  spec.elevator_rate_degps = RangeLimit{std::nullopt, 3.5, ""};
  const SpecificationEvaluation e = evaluate(spec, r, plant);
  REQUIRE(e.margins.size() == 8);
  auto check = [&e](std::size_t i, const char* limit, double margin, double time) {
    INFO(limit);
    CHECK(e.margins[i].limit == limit);
    CHECK(e.margins[i].margin == Approx(margin).margin(1e-9));
    CHECK(e.margins[i].worst_time_s == time);
  };
  check(0, "max_total_error_m", 3.0 - 3.5, 2.0);
  check(1, "settled_error.max_total_error_m", 0.5 - 1.0, 3.0);  // t >= 2.5 s only
  check(2, "angle_of_attack_deg.min", -1.0, 4.0);
  check(3, "angle_of_attack_deg.max", 1.0, 2.0);
  check(4, "thrust_to_weight.min", 0.05 - 0.08, 3.0);
  check(5, "elevator_deg.min", -1.0, 2.0);
  check(6, "elevator_deg.max", 5.0, 4.0);
  check(7, "elevator_rate_degps.max", 3.5 - 4.0, 3.0);
  CHECK(e.margins[3].unit == "deg");
  CHECK(e.margins[3].worst_value == Approx(9.0).margin(1e-9));
  // Relative to the range's width (10 deg), else to the bound.
  CHECK(e.margins[3].relative_margin == Approx(0.1).margin(1e-9));
  CHECK(e.margins[4].relative_margin == Approx(-0.03 / 0.08).margin(1e-9));
  CHECK(e.verdict == Verdict::fail);
  CHECK_THAT(e.message, Contains("max_total_error_m by 0.5 m at t = 2.00 s"));
  CHECK_THAT(e.message, Contains("thrust_to_weight.min by 0.03 1 at t = 3.00 s"));
  REQUIRE(e.worst() != nullptr);
  CHECK(e.worst()->limit == "settled_error.max_total_error_m");  // -0.5/0.5 is the worst
  CHECK(to_json(e)["margins"][2]["limit"] == "angle_of_attack_deg.min");

  SECTION("within every limit: pass, and all margins non-negative") {
    Specification loose;
    loose.max_total_error_m = 3.6;
    loose.angle_of_attack_deg = RangeLimit{-2.0, std::nullopt, ""};
    const SpecificationEvaluation p = evaluate(loose, r, plant);
    CHECK(p.verdict == Verdict::pass);
    CHECK(p.message.empty());
    CHECK(p.margins[0].margin == Approx(0.1).margin(1e-9));
    CHECK(p.margins[1].margin == Approx(1.0).margin(1e-9));
  }
  SECTION("a run that stopped early has its class, and the margins of what it flew") {
    r.failure = SimulationFailureReport{SimulationFailure::diverged, 4.5, "pitch 1.2 rad"};
    const SpecificationEvaluation d = evaluate(spec, r, plant);
    CHECK(d.verdict == Verdict::diverged);
    CHECK(d.message == "pitch 1.2 rad");
    CHECK(*d.failed_at_s == 4.5);
    CHECK(d.margins[0].margin == Approx(-0.5).margin(1e-9));
  }
  SECTION("a settling time past the end of a finished run is refused") {
    spec.settled_error->after_s = 10.0;
    CHECK_THROWS_WITH(evaluate(spec, r, plant), StartsWith("spec.settled_error.after_s = 10 s"));
  }
  SECTION("no elevator limits for a plant that does not know its elevator") {
    const Plant model_only(plant.model());
    CHECK_THROWS_AS(evaluate(spec, r, model_only), InputError);
  }
}

TEST_CASE("specification: the Fig 6 run passes generous limits and fails a tight error limit",
          "[specification]") {
  const Plant plant(dc8_default());
  const ScaledModel& model = plant.model();
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, command, 130.0);
  const TrackingController controller(
      model, command, printed_gains_with_feedforward(),
      std::make_shared<const BoundedPitchReference>(invert_picard(dynamics)));
  State start;
  start << 0.0, 130.0 / model.g, 0.0, 0.0, 0.0227, 0.0;
  const SimulationResult r = simulate_closed_loop(plant, controller, start);
  const TrackingMetrics metrics = tracking_metrics(r);

  const Specification generous = specification_from_json({
      {"max_total_error_m", 1.0},
      {"settled_error", {{"after_s", 20.0}, {"max_total_error_m", 0.05}}},
      {"angle_of_attack_deg", {{"min", -5.0}, {"max", 14.0}}},
      {"normal_load_factor_g", {{"min", -1.0}, {"max", 2.5}}},
      {"pitch_deg", {{"min", -20.0}, {"max", 25.0}}},
      {"thrust_to_weight", {{"min", 0.0}, {"max", 0.35}}},
      {"elevator_deg", {{"min", -25.0}, {"max", 25.0}}},
  });
  const SpecificationEvaluation pass = evaluate(generous, r, plant);
  CHECK(pass.verdict == Verdict::pass);
  for (const LimitMargin& m : pass.margins) {
    INFO(m.limit << " margin " << m.margin << " at " << m.worst_time_s << " s");
    CHECK(m.margin > 0.0);
  }
  // The error margin is the limit less the run's largest error, where it occurred.
  CHECK(pass.margins[0].margin == Approx(1.0 - metrics.max_total_error_m).epsilon(1e-12));
  CHECK(pass.margins[0].worst_time_s == metrics.time_of_max_total_error_s);
  // The manoeuvre's load factor stays near 1 g (z_c'' is at most 0.035 g): 2.5 - n > 1.4 g.
  CHECK(pass.margins[5].limit == "normal_load_factor_g.max");
  CHECK(pass.margins[5].margin > 1.4);
  CHECK(pass.margins[5].margin < 1.5);

  const Specification tight = specification_from_json({{"max_total_error_m", 0.01}});
  const SpecificationEvaluation fail = evaluate(tight, r, plant);
  CHECK(fail.verdict == Verdict::fail);
  REQUIRE(fail.margins.size() == 1);
  CHECK(fail.margins[0].margin == Approx(0.01 - metrics.max_total_error_m).epsilon(1e-12));
  CHECK(fail.margins[0].margin < -0.018);
  CHECK_THAT(fail.message, Contains("max_total_error_m by 0.01827 m"));
}
