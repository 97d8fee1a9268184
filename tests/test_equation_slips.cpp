// The printed equation slips of the controller side: each changes exactly the terms
// it names, none changes nothing, and the plant stays the derived eqs (6)-(10).
#include <cmath>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/control_transform.hpp"
#include "ctol/model/equation_slips.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;

namespace {

ScaledModel with_slips(std::string_view list) {
  ScaledModel m = scale(dc8_default());
  m.slips = parse_slips(list);
  return m;
}

// A climbing, pitching state away from trim and a demand with both components.
State fixed_state() {
  State s;
  s << 50.0, 125.0 / 9.80665, 3.0, 0.9, 0.08, 0.12;
  return s;
}
const Demand kDemand{0.03, -0.04};

}  // namespace

TEST_CASE("slips: parse, describe and refuse unknown names", "[equation_slips]") {
  CHECK_FALSE(parse_slips("").any());
  CHECK_FALSE(parse_slips("none").any());
  const EquationSlips s = parse_slips("quadratic_14,thrust_13,b_24");
  CHECK(s.thrust_13);
  CHECK_FALSE(s.k2_13);
  CHECK(s.quadratic_14);
  CHECK_FALSE(s.a42_sign);
  CHECK(s.b_24);
  CHECK(describe(s) == "thrust_13,quadratic_14,b_24");
  CHECK(describe(EquationSlips{}) == "none");
  CHECK(parse_slips(describe(s)) == s);
  CHECK(to_json(s) == nlohmann::json({"thrust_13", "quadratic_14", "b_24"}));
  CHECK(to_json(EquationSlips{}) == nlohmann::json::array());
  CHECK_THROWS_AS(parse_slips("thrust13"), InputError);
  CHECK_THROWS_WITH(parse_slips("k2_13,thrust13"),
                    Catch::Contains("'thrust13'") && Catch::Contains("thrust_13") &&
                        Catch::Contains("quadratic_14") && Catch::Contains("b_24"));
  CHECK_THROWS_WITH(parse_slips("k2_13,k2_13"), Catch::Contains("twice"));
  CHECK_THROWS_AS(parse_slips("k2_13,"), InputError);  // an empty name is unknown
  CHECK_FALSE(scale(dc8_default()).slips.any());
}

TEST_CASE("slips: the LQR-only slips leave the transform bit-identical", "[equation_slips]") {
  const ScaledModel derived = scale(dc8_default());
  for (const char* list : {"a42_sign", "b_24", "a42_sign,b_24"}) {
    const Controls a = transform_controls(derived, fixed_state(), kDemand);
    const Controls b = transform_controls(with_slips(list), fixed_state(), kDemand);
    CHECK(a.u_x == b.u_x);
    CHECK(a.u_m == b.u_m);
  }
}

TEST_CASE("slips: thrust_13 changes only the thrust term of (13)", "[equation_slips]") {
  const ScaledModel derived = scale(dc8_default());
  const ScaledModel slipped = with_slips("thrust_13");
  const FlightPath p = flight_path(fixed_state());
  const Controls a = transform_controls(derived, fixed_state(), kDemand);
  const Controls b = transform_controls(slipped, fixed_state(), kDemand);
  CHECK(a.u_x == b.u_x);  // (14) is not touched
  // eps u_m: +(1 + K1) u_x sin(alpha) instead of -(1 - K1) u_x sin(alpha): 2 u_x sin(alpha).
  const double named_term = 2.0 * a.u_x * p.sin_alpha;
  REQUIRE(std::abs(named_term) > 1e-3);
  CHECK(derived.eps * (b.u_m - a.u_m) == Approx(named_term).epsilon(1e-12));
}

TEST_CASE("slips: k2_13 drops only the (K2/m) v theta' term of (13)", "[equation_slips]") {
  const ScaledModel derived = scale(dc8_default());
  const ScaledModel slipped = with_slips("k2_13");
  const FlightPath p = flight_path(fixed_state());
  const Controls a = transform_controls(derived, fixed_state(), kDemand);
  const Controls b = transform_controls(slipped, fixed_state(), kDemand);
  CHECK(a.u_x == b.u_x);
  const double named_term = -derived.K2_over_m * p.v * fixed_state()[state_index::theta_dot];
  REQUIRE(std::abs(named_term) > 1e-3);
  CHECK(derived.eps * (b.u_m - a.u_m) == Approx(named_term).epsilon(1e-12));
  // Both slips together: the sum of the two terms, nothing else.
  const Controls both = transform_controls(with_slips("thrust_13,k2_13"), fixed_state(), kDemand);
  CHECK(derived.eps * (both.u_m - a.u_m) ==
        Approx(named_term + 2.0 * a.u_x * p.sin_alpha).epsilon(1e-12));
}

TEST_CASE("slips: quadratic_14 is the printed delta, b, c of (14) and (13) stays derived",
          "[equation_slips]") {
  const ScaledModel m = with_slips("quadratic_14");
  const State s = fixed_state();
  const FlightPath p = flight_path(s);
  const double theta = s[state_index::theta];
  const double v2 = p.v * p.v;
  const double N = (kDemand.v_z + 1.0) * p.cos_gamma - kDemand.v_x * p.sin_gamma;
  // The printed (14), term by term.
  const double delta = m.K3 * std::pow(p.sin_alpha / p.v, 2) * p.cos_alpha;
  const double b = (m.K3 / v2) * std::sin(2.0 * p.alpha) * N - p.cos_alpha * p.cos_alpha;
  const double c = (m.K3 / v2) * N * N * p.cos_alpha + N * p.sin_alpha +
                   (kDemand.v_z + 1.0) * std::sin(theta) + kDemand.v_x * std::cos(theta) +
                   m.a_d * v2 * p.cos_alpha;
  const ThrustQuadratic q = thrust_quadratic(m, p, kDemand);
  CHECK(q.a == Approx(delta).epsilon(1e-13));
  CHECK(-q.beta == Approx(b).epsilon(1e-13));
  CHECK(q.C == Approx(c).epsilon(1e-12));
  const Controls u = transform_controls(m, s, kDemand);
  CHECK(delta * u.u_x * u.u_x + b * u.u_x + c == Approx(0.0).margin(1e-13));
  // The root finite as sin(alpha) -> 0: near -c/b, not near -b/delta.
  CHECK(u.u_x == Approx(-c / b).epsilon(0.05));
  // (13) with that thrust is the derived one.
  const double lift0 = lift_without_controls(m, p, s[state_index::theta_dot]);
  CHECK(m.eps * u.u_m == Approx(N - lift0 - (1.0 - m.K1) * u.u_x * p.sin_alpha).epsilon(1e-12));
  // The printed and derived thrusts differ: the slip is not a rescaling of (14).
  const Controls derived = transform_controls(scale(dc8_default()), s, kDemand);
  CHECK(std::abs(u.u_x - derived.u_x) > 1e-3);
}

TEST_CASE("slips: where the printed (14) has no real root the transform says so",
          "[equation_slips]") {
  const ScaledModel m = with_slips("quadratic_14");
  State s;
  s << 0.0, 60.0 / 9.80665, 0.0, 0.0, 0.45, 0.0;
  const Demand d{0.0, 20.0};
  const ThrustQuadratic q = thrust_quadratic(m, flight_path(s), d);
  REQUIRE(q.beta * q.beta - 4.0 * q.a * q.C < 0.0);
  CHECK_THROWS_AS(transform_controls(m, s, d), TransformError);
  CHECK_THROWS_WITH(transform_controls(m, s, d), Catch::Contains("printed (14)") &&
                                                     Catch::Contains("no real thrust") &&
                                                     Catch::Contains("at state"));
  CHECK_NOTHROW(transform_controls(scale(dc8_default()), s, d));  // the derived one has a root
}

TEST_CASE("slips: trim, nominal system and the LQR-only slips", "[equation_slips]") {
  const ScaledModel derived = scale(dc8_default());
  const NominalSystem n = nominal_system(derived, 130.0);
  // The differences route agrees with the analytic Jacobians on the derived model.
  const NominalSystem by_differences = nominal_system_by_differences(derived, 130.0);
  CHECK((by_differences.A - n.A).cwiseAbs().maxCoeff() < 1e-7 * n.A.cwiseAbs().maxCoeff());
  CHECK((by_differences.B - n.B).cwiseAbs().maxCoeff() < 1e-7 * n.B.cwiseAbs().maxCoeff());

  const NominalSystem flipped = nominal_system(with_slips("a42_sign"), 130.0);
  CHECK(flipped.A(3, 1) == -n.A(3, 1));
  Eigen::Matrix4d rest = flipped.A;
  rest(3, 1) = n.A(3, 1);
  CHECK(rest == n.A);
  CHECK(flipped.B == n.B);
  const NominalSystem printed_b = nominal_system(with_slips("b_24"), 130.0);
  CHECK(printed_b.A == n.A);
  CHECK(printed_b.B == Eigen::Vector4d(0.0, 1.0, 0.0, 1.0));

  // k2_13 at trim (theta' = 0): the same trim, and only a44 = (K2/m) v / eps drops out.
  const NominalSystem no_k2 = nominal_system(with_slips("k2_13"), 130.0);
  CHECK(no_k2.trim.theta == n.trim.theta);
  CHECK(no_k2.A(3, 3) == Approx(0.0).margin(1e-8));
  CHECK(n.A(3, 3) == Approx(derived.K2_over_m * (130.0 / derived.g) / derived.eps));
  for (int j : {1, 2}) CHECK(no_k2.A(3, j) == Approx(n.A(3, j)).epsilon(1e-8));
  CHECK(no_k2.B[3] == Approx(n.B[3]).epsilon(1e-8));

  // thrust_13: the controller's trim solves the printed (13) = 0 (u_m = 0) and differs.
  const ScaledModel thrust = with_slips("thrust_13");
  const TrimPoint t = trim_level_flight(thrust, 130.0);
  CHECK(t.theta != n.trim.theta);
  const FlightPath p = flight_path(t.state);
  // (13) as printed with v = 0 (the K2 term, kept here, vanishes at theta' = 0).
  const double printed_13 = (1.0 + derived.K1) * t.controls.u_x * p.sin_alpha +
                            (derived.K1 + 1.0) * p.cos_gamma -
                            derived.a_l * p.v * p.v * (1.0 + derived.c * p.alpha);
  CHECK(t.state[state_index::theta_dot] == 0.0);
  CHECK(printed_13 == Approx(0.0).margin(1e-12));
}

TEST_CASE("slips: the internal dynamics (41) carry the slips of (13)", "[equation_slips]") {
  const ScaledModel derived = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{});
  const CommandPoint c = command->at(30.0);
  const double theta = 0.03, theta_dot = 0.02;
  const Controls a = exact_tracking_controls(derived, c, theta, theta_dot);
  const Controls b = exact_tracking_controls(with_slips("thrust_13,k2_13"), c, theta, theta_dot);
  CHECK(a.u_x == b.u_x);
  const CommandPoint cs = scaled(c, derived.g);
  State s;
  s << cs.x, cs.x_dot, cs.z, cs.z_dot, theta, theta_dot;
  const FlightPath p = flight_path(s);
  CHECK(derived.eps * (b.u_m - a.u_m) ==
        Approx(2.0 * a.u_x * p.sin_alpha - derived.K2_over_m * p.v * theta_dot).epsilon(1e-11));
  // The Picard iterate's fast path evaluates the same slipped equations, bit for bit.
  for (const char* list : {"thrust_13", "k2_13", "quadratic_14", "thrust_13,k2_13,quadratic_14"}) {
    const InternalDynamics dynamics(with_slips(list), command, 130.0);
    const std::vector<double> t = {-1.0, 0.0, 30.0, 120.0};
    const auto points = dynamics.at_points(t, {1, -1, 1, 1});
    std::vector<double> out;
    (*points)({0.02, 0.03, 0.01, 0.02}, {0.0, 0.01, -0.02, 0.0}, out);
    CHECK(out[0] == dynamics(0.02, 0.0, -1.0, 1));
    CHECK(out[1] == dynamics(0.03, 0.01, 0.0, -1));
    CHECK(out[2] == dynamics(0.01, -0.02, 30.0, 1));
    CHECK(out[2] == internal_dynamics(with_slips(list), command->at(30.0), 0.01, -0.02));
  }
}

TEST_CASE("slips: a slipped controller on the derived plant is integrated against the plant",
          "[equation_slips]") {
  const AircraftData aircraft = dc8_default();
  const Plant plant(aircraft);
  const ScaledModel derived = scale(aircraft);
  CHECK_FALSE(plant.model().slips.any());
  CHECK_THROWS_WITH(Plant(with_slips("thrust_13")),
                    Catch::Contains("thrust_13") && Catch::Contains("(6)-(10)"));

  // At a fixed state the plant's right-hand side is the derived one, while the slipped
  // controller's transform gives other controls for the same demand.
  const Measurement at = measure(fixed_state());
  const Controls u{0.12, 0.3};
  CHECK(plant.derivative(at, u) == state_derivative(derived, fixed_state(), u));
  const Controls slipped_u = transform_controls(with_slips("thrust_13"), fixed_state(), kDemand);
  const Controls derived_u = transform_controls(derived, fixed_state(), kDemand);
  CHECK(std::abs(slipped_u.u_m - derived_u.u_m) > 1e-3);
  // The derived transform realises the demand on the plant; the slipped one does not.
  const Accelerations realised = accelerations(plant.model(), fixed_state(), derived_u);
  CHECK(realised.z_ddot == Approx(kDemand.v_z).margin(1e-12));
  const Accelerations missed = accelerations(plant.model(), fixed_state(), slipped_u);
  CHECK(std::abs(missed.z_ddot - kDemand.v_z) > 1e-4);

  // In a closed-loop run the sampled velocities change as eqs (6)-(10) with the applied
  // controls say, not as the controller's demand.
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{});
  const ScaledModel controller_model = with_slips("thrust_13,k2_13");
  const auto reference = std::make_shared<const ConstantPitchReference>(
      trim_level_flight(controller_model, 130.0).theta);
  const TrackingController controller(controller_model, command, printed_gains_with_feedforward(),
                                      reference);
  State start;
  start << 0.0, 130.0 / derived.g, 0.0, 0.0, 0.0227, 0.0;
  SimulationOptions options;
  options.duration_s = 1.0;
  const SimulationResult r = simulate_closed_loop(plant, controller, start, options);
  // Over two output steps, z' changes by the integral of z'' (Simpson's rule, error O(h^5)).
  const std::size_t i = r.samples.size() / 2;
  const double h = r.samples[i + 1].t - r.samples[i].t;
  auto plant_z_ddot = [&](std::size_t j) {
    return accelerations(derived, r.samples[j].state, r.samples[j].controls).z_ddot;
  };
  auto demanded_z_ddot = [&](std::size_t j) { return r.samples[j].demand.v_z; };
  auto simpson = [&](auto f) { return h / 3.0 * (f(i - 1) + 4.0 * f(i) + f(i + 1)); };
  const double change =
      r.samples[i + 1].state[state_index::z_dot] - r.samples[i - 1].state[state_index::z_dot];
  CHECK(change == Approx(simpson(plant_z_ddot)).margin(1e-9));
  CHECK(std::abs(change - simpson(demanded_z_ddot)) > 1e-6);
  CHECK(std::abs(plant_z_ddot(i) - demanded_z_ddot(i)) > 1e-4);
}
