// The nominal nonminimum phase system (24) and the zero dynamics (18).
#include <cmath>

#include <Eigen/Eigenvalues>
#include <catch2/catch.hpp>

#include "ctol/model/control_transform.hpp"
#include "ctol/model/normal_form.hpp"

using namespace ctol;

namespace {

// theta'' of the exact closed loop in normal-form coordinates (e_z, e_z', theta~, theta') with
// e_x = 0, x' = v*, and demand (v_x, v_z) = (0, v_z~): the map that (24) linearises.
double pitch_acceleration(const ScaledModel& m, const TrimPoint& trim, const Eigen::Vector4d& z,
                          double v_z) {
  State s = trim.state;
  s[state_index::z] = z[0];
  s[state_index::z_dot] = z[1];
  s[state_index::theta] = trim.theta + z[2];
  s[state_index::theta_dot] = z[3];
  return transform_controls(m, s, {0.0, v_z}).u_m;
}

}  // namespace

TEST_CASE("normal form: analytic A and B match central differences of the transform",
          "[normal_form]") {
  const ScaledModel m = scale(dc8_default());
  for (double speed : {100.0, 130.0, 180.0}) {
    const NominalSystem n = nominal_system(m, speed);
    const double h = 1e-5;
    for (int j = 0; j < 4; ++j) {
      Eigen::Vector4d plus = Eigen::Vector4d::Zero(), minus = Eigen::Vector4d::Zero();
      plus[j] = h;
      minus[j] = -h;
      const double numeric =
          (pitch_acceleration(m, n.trim, plus, 0.0) - pitch_acceleration(m, n.trim, minus, 0.0)) /
          (2 * h);
      INFO(speed << " m/s, column " << j);
      CHECK(n.A(3, j) == Approx(numeric).epsilon(1e-7).margin(1e-8));
    }
    const double numeric_b = (pitch_acceleration(m, n.trim, Eigen::Vector4d::Zero(), h) -
                              pitch_acceleration(m, n.trim, Eigen::Vector4d::Zero(), -h)) /
                             (2 * h);
    CHECK(n.B(3) == Approx(numeric_b).epsilon(1e-7));
    // Structure of (24): two integrators, no altitude dependence, input through e_z''.
    CHECK(n.A(0, 1) == 1.0);
    CHECK(n.A(2, 3) == 1.0);
    CHECK(n.A(3, 0) == 0.0);
    CHECK(n.A.row(1).isZero());
    CHECK(n.B(1) == 1.0);
    // theta' enters only through the pitch-rate lift, so a44 = (K2/m) v / eps exactly.
    CHECK(n.A(3, 3) == Approx(m.K2_over_m * speed / m.g / m.eps).epsilon(1e-14));
    // b4 = 1/eps up to the thrust tilt sin(alpha*): the printed B = (0,1,0,1) reads (0,1,0,1/eps).
    CHECK(n.B(3) * m.eps == Approx(1.0).margin(2 * std::abs(std::sin(n.trim.theta))));
  }
}

TEST_CASE("normal form: the zero dynamics at 130 m/s are a saddle", "[normal_form]") {
  const ScaledModel m = scale(dc8_default());
  const NominalSystem n = nominal_system(m, 130.0);
  const Eigen::Vector2d zero = zero_dynamics_eigenvalues(n);
  CHECK(zero[0] < 0.0);
  CHECK(zero[1] > 0.0);
  // They are the eigenvalues of the pitch block of A.
  const Eigen::Matrix2d block = n.A.block<2, 2>(2, 2);
  Eigen::EigenSolver<Eigen::Matrix2d> solver(block);
  const Eigen::Vector2cd lambda = solver.eigenvalues();
  const double low = std::min(lambda[0].real(), lambda[1].real());
  const double high = std::max(lambda[0].real(), lambda[1].real());
  CHECK(zero[0] == Approx(low).epsilon(1e-12));
  CHECK(zero[1] == Approx(high).epsilon(1e-12));
}

TEST_CASE("normal form: eq (18) agrees with A(3,2) to the order of its approximation",
          "[normal_form]") {
  // Eq (18) linearises at theta = 0 and keeps the printed sign of the thrust term of (13),
  // +(1+K1) u_x; the derived (13) has -(1-K1) u_x. With u_x ~ a_d v^2 + K3/v^2 the two differ by
  // about 2 u_x*/|eps| (plus O(alpha*) terms), far below the lift term a_l c v^2/|eps|.
  const ScaledModel m = scale(dc8_default());
  for (double speed : {100.0, 130.0, 180.0}) {
    const NominalSystem n = nominal_system(m, speed);
    const double eq18 = zero_dynamics_coefficient_eq18(m, speed);
    const double u_x = n.trim.controls.u_x;
    const double order = 2.0 * u_x / std::abs(m.eps);
    INFO(speed << " m/s: A(3,2) " << n.A(3, 2) << ", eq (18) " << eq18 << ", 2 u_x/|eps| "
               << order);
    CHECK(std::abs(n.A(3, 2) - eq18) < 1.25 * order + 2 * std::abs(n.trim.theta) * n.A(3, 2));
    CHECK(std::abs(n.A(3, 2) - eq18) < 0.05 * n.A(3, 2));
  }
}

TEST_CASE("normal form: the differences route (used for printed slips) matches the analytic one",
          "[normal_form]") {
  const ScaledModel m = scale(dc8_default());
  for (double speed : {100.0, 130.0, 180.0}) {
    const NominalSystem analytic = nominal_system(m, speed);
    const NominalSystem differences = nominal_system_by_differences(m, speed);
    CHECK(differences.trim.theta == analytic.trim.theta);
    for (int j = 1; j < 4; ++j) {
      CHECK(differences.A(3, j) == Approx(analytic.A(3, j)).epsilon(1e-8).margin(1e-9));
    }
    CHECK(differences.B[3] == Approx(analytic.B[3]).epsilon(1e-8));
  }
}
