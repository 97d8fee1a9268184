// The eps = 0 design (refs 3, 5, 17): exact on the model it was designed for.
#include <cmath>
#include <numbers>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/approximate_minimum_phase.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/dual.hpp"
#include "ctol/simulation/simulation.hpp"

using namespace ctol;

TEST_CASE("approximate minimum phase: the eps = 0 model keeps everything but the coupling",
          "[approximate_minimum_phase]") {
  const ScaledModel m = scale(dc8_default());
  const ScaledModel m0 = minimum_phase_approximation(m);
  CHECK(m0.eps == 0.0);
  CHECK(m0.K1 == 0.0);
  CHECK(m0.K2_over_m == 0.0);
  CHECK(m0.a_l == m.a_l);
  CHECK(m0.c == m.c);
  CHECK(m0.K3 == m.K3);
  const TrimPoint trim = level_trim_without_coupling(m0, 130.0);
  const Accelerations a = accelerations(m0, trim.state, trim.controls);
  CHECK(std::abs(a.x_ddot) < 1e-14);
  CHECK(std::abs(a.z_ddot) < 1e-14);
  // Close to the coupled aircraft's trim (the coupling changes lift by about eps u_m = 0).
  CHECK(trim.theta == Approx(trim_level_flight(m, 130.0).theta).epsilon(0.05));
}

TEST_CASE("approximate minimum phase: dual numbers differentiate the model exactly",
          "[approximate_minimum_phase]") {
  const ScaledModel m = scale(dc8_default());
  // d/dtheta of x'' at a state, against a central difference.
  const double xd = 13.2, zd = 0.4, theta = 0.05, theta_dot = 0.01, ux = 0.2, um = 0.1;
  const Dual<double> th(theta, 1.0);
  const AccelerationsOf<Dual<double>> a =
      accelerations(m, flight_path_of(Dual<double>(xd), Dual<double>(zd), th),
                    Dual<double>(theta_dot), Dual<double>(ux), Dual<double>(um));
  const double h = 1e-6;
  auto x_ddot = [&](double t) {
    return accelerations(m, flight_path_of(xd, zd, t), theta_dot, ux, um).x_ddot;
  };
  CHECK(a.x_ddot.value == x_ddot(theta));
  CHECK(a.x_ddot.derivative ==
        Approx((x_ddot(theta + h) - x_ddot(theta - h)) / (2 * h)).epsilon(1e-7));
}

TEST_CASE("approximate minimum phase: on an eps = 0 plant the error obeys (s + lambda)^4",
          "[approximate_minimum_phase]") {
  // The NOE command's z_c'' jumps at t = 0 by J; from trim on the command, e_z then follows the
  // closed form of (s + lambda)^4 e = 0 with e(0) = e'(0) = e'''(0) = 0, e''(0) = -J:
  // e_z(t) = -(J/2) t^2 (1 + lambda t) exp(-lambda t), and e_x = 0.
  const ScaledModel m0 = minimum_phase_approximation(scale(dc8_default()));
  const Plant plant(m0);
  const TrimPoint trim = level_trim_without_coupling(m0, 130.0);
  const auto command = std::make_shared<const NoeManeuver>();
  const double jump = 125.0 * std::pow(std::numbers::pi / 60.0, 2);
  for (const double lambda : {1.0, 3.0}) {
    const ApproximateMinimumPhaseController controller(m0, command, lambda, trim.controls.u_x);
    SimulationOptions options;
    options.duration_s = 30.0;
    const SimulationResult r = simulate_closed_loop(plant, controller, trim.state, options);
    double worst = 0.0, worst_x = 0.0, largest = 0.0;
    for (const TrajectorySample& s : r.samples) {
      const double expected =
          -0.5 * jump * s.t * s.t * (1.0 + lambda * s.t) * std::exp(-lambda * s.t);
      worst = std::max(worst, std::abs(error_z_m(s, r.g) - expected));
      worst_x = std::max(worst_x, std::abs(error_x_m(s, r.g)));
      largest = std::max(largest, std::abs(expected));
    }
    INFO("lambda " << lambda << ": largest error " << largest << " m, deviation " << worst);
    CHECK(largest > 0.01);
    CHECK(worst < 1e-6 * largest);
    CHECK(worst_x < 1e-7);
  }
}

TEST_CASE("approximate minimum phase: bad inputs are refused", "[approximate_minimum_phase]") {
  const ScaledModel m = scale(dc8_default());
  const auto command = std::make_shared<const NoeManeuver>();
  CHECK_THROWS_AS(ApproximateMinimumPhaseController(m, command, 0.0, 0.1), InputError);
  CHECK_THROWS_AS(ApproximateMinimumPhaseController(m, nullptr, 1.0, 0.1), InputError);
  CHECK_THROWS_AS(level_trim_without_coupling(m, -1.0), InputError);
}
