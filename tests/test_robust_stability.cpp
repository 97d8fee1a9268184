// The paper's tracking result measured (Assumptions 1-2, ultimate bound): the Lyapunov solver,
// the certificate against the CARE, the perturbation g^ against its definition, and the bound
// against scalar systems solved by hand.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "ctol/analysis/robust_stability.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/aircraft.hpp"

using namespace ctol;
using Catch::Matchers::Contains;

namespace {

ScaledModel dc8() {
  return scale(dc8_default());
}

FeedbackGains lqr_gains(const ScaledModel& m) {
  FeedbackGains g = printed_gains_feedback_only();
  g.k = lqr_k(nominal_system(m, 130.0));
  return g;
}

// Few samples: enough to exercise every path in well under a second.
TheoremOptions coarse_options() {
  TheoremOptions o;
  o.time_step_s = 2.0;
  o.random_directions = 4;
  o.radii_fraction = {0.1, 1.0};
  o.scan_radii = {0.05};
  return o;
}

std::shared_ptr<const Command> noe(double height_m = 250.0) {
  NoeParameters p;
  p.height_m = height_m;
  return std::make_shared<const NoeManeuver>(p);
}

// dF/dz^ at 0 by central differences of the vector field itself (not of the module's jacobian).
Eigen::Matrix4d vector_field_jacobian(const ClosedLoopPerturbation& loop, double t, double h) {
  Eigen::Matrix4d J;
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector4d step = h * Eigen::Vector4d::Unit(j);
    J.col(j) = (loop.vector_field(t, step) - loop.vector_field(t, -step)) / (2.0 * h);
  }
  return J;
}

// The bounds of V = p x^2 for x' = -a x: P = p, A_c' P + P A_c = -2 a p = -Q^.
LyapunovBounds scalar_bounds(double a, double p) {
  return {p, p, 2.0 * a * p};
}

}  // namespace

TEST_CASE("robust stability: the Lyapunov solver against closed forms and its errors",
          "[robust_stability]") {
  // Scalar: 2 a x + c = 0.
  const LyapunovSolution s =
      solve_lyapunov(Eigen::MatrixXd::Constant(1, 1, -2.0), Eigen::MatrixXd::Constant(1, 1, 4.0));
  CHECK(s.X(0, 0) == Approx(1.0).epsilon(1e-15));
  // Diagonal A: X_ij = -C_ij / (a_i + a_j).
  Eigen::Matrix3d A = Eigen::Vector3d(-1.0, -2.0, -5.0).asDiagonal();
  Eigen::Matrix3d C;
  C << 2, 1, 0.5, 1, 3, -1, 0.5, -1, 4;
  const Eigen::MatrixXd X = solve_lyapunov(A, C).X;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) CHECK(X(i, j) == Approx(-C(i, j) / (A(i, i) + A(j, j))));
  }
  // A non-normal Hurwitz A: the residual is what the solver claims.
  Eigen::Matrix3d B;
  B << -1, 10, 0, 0, -2, 30, 0, 0, -0.5;
  const LyapunovSolution n = solve_lyapunov(B, Eigen::Matrix3d::Identity());
  const Eigen::MatrixXd R = B.transpose() * n.X + n.X * B + Eigen::MatrixXd::Identity(3, 3);
  CHECK(R.norm() < 1e-10 * n.X.norm());
  CHECK(n.relative_residual < 1e-14);
  // Eigenvalues +1 and -1 sum to zero: no unique solution.
  const Eigen::Matrix2d saddle = Eigen::Vector2d(1.0, -1.0).asDiagonal();
  CHECK_THROWS_AS(solve_lyapunov(saddle, Eigen::Matrix2d::Identity()), DesignError);
  CHECK_THROWS_AS(solve_lyapunov(Eigen::MatrixXd::Identity(2, 3), Eigen::Matrix2d::Identity()),
                  InputError);
  Eigen::Matrix2d asymmetric;
  asymmetric << 1, 2, 0, 1;
  CHECK_THROWS_WITH(solve_lyapunov(-Eigen::Matrix2d::Identity(), asymmetric),
                    Contains("not symmetric"));
}

TEST_CASE("robust stability: for the LQR gains A_c, P and Q^ are those of the CARE design",
          "[robust_stability]") {
  const NominalSystem n = nominal_system(dc8(), 130.0);
  const LqrWeights w;
  const LqrDesign design = design_pitch_loop(n, w);
  const Eigen::Vector4d k = design.K.row(0).transpose();
  const PitchLoopCertificate c = pitch_loop_certificate(n, k, w);
  REQUIRE(c.lqr_gains);
  CHECK(c.P_source == "care");
  // Eigenvalues of A - B K against those the LQR design reports, as sets.
  for (int i = 0; i < 4; ++i) {
    double nearest = 1e300;
    for (Eigen::Index j = 0; j < design.closed_loop_eigenvalues.size(); ++j) {
      nearest = std::min(nearest, std::abs(c.eigenvalues[i] - design.closed_loop_eigenvalues[j]));
    }
    CHECK(nearest < 1e-9 * std::abs(c.eigenvalues[i]));
  }
  // The Lyapunov generalisation gives the CARE's P, and K' R K = P B R^-1 B' P.
  const Eigen::Matrix4d KRK = k * w.R * k.transpose();
  const Eigen::Matrix4d PBBP = design.P * n.B * n.B.transpose() * design.P / w.R;
  CHECK((KRK - PBBP).norm() < 1e-10 * PBBP.norm());
  const Eigen::MatrixXd P_lyap = solve_lyapunov(c.A_c, w.Q + KRK).X;
  CHECK((P_lyap - design.P).norm() < 1e-9 * design.P.norm());
  CHECK((c.Q_hat - (w.Q + KRK)).norm() < 1e-10 * c.Q_hat.norm());
  // Gains a hair off the LQR ones take the Lyapunov path and land on (nearly) the same P.
  const PitchLoopCertificate off = pitch_loop_certificate(n, k * (1.0 + 1e-7), w);
  CHECK(off.P_source == "lyapunov");
  CHECK((off.P - design.P).norm() < 1e-5 * design.P.norm());
  CHECK(c.relative_residual < 1e-12);
}

TEST_CASE("robust stability: the printed and the LQR gains both give a Hurwitz A_c",
          "[robust_stability]") {
  const ScaledModel m = dc8();
  const NominalSystem n = nominal_system(m, 130.0);
  for (const Eigen::Vector4d& k : {printed_k(), lqr_gains(m).k}) {
    const PitchLoopCertificate c = pitch_loop_certificate(n, k, LqrWeights{});
    CHECK(c.hurwitz);
    CHECK(c.eigenvalues.real().maxCoeff() < 0.0);
    CHECK(c.bounds.lambda_min_P > 0.0);
    CHECK(c.bounds.lambda_min_Q_hat >= 0.5 - 1e-12);  // Q^ >= Q = diag(0.5, 5, 1, 1)
    CHECK(c.k_max == Approx(admissible_k_max(c.bounds)));
  }
  // Without the pitch loop the nominal saddle stays: Assumption 1 fails, and the report says so.
  FeedbackGains none = printed_gains_feedback_only();
  none.k.setZero();
  const TheoremReport rep = evaluate_theorem(m, none, noe(), 130.0, LqrWeights{}, coarse_options());
  CHECK_FALSE(rep.assumption1);
  CHECK_FALSE(rep.assumption2);
  CHECK_THAT(rep.failed_condition, Contains("Assumption 1"));
}

TEST_CASE("robust stability: only the pitch row of g^ is nonzero", "[robust_stability]") {
  const ScaledModel m = dc8();
  const ClosedLoopPerturbation loop(m, printed_gains_feedback_only(), noe(), 130.0);
  const Eigen::Vector4d zs[] = {{0.0, 0.0, 0.0, 0.0},
                                {0.03, -0.02, 0.01, 0.02},
                                {-0.05, 0.04, -0.03, -0.01},
                                {0.1, 0.0, 0.02, 0.0}};
  for (double t : {0.0, 17.3, 60.0, 95.0, 130.0}) {
    for (const Eigen::Vector4d& z : zs) {
      const Eigen::Vector4d g = loop.perturbation(t, z);
      const Eigen::Vector4d F = loop.vector_field(t, z);
      INFO("t = " << t << ", z^ = " << z.transpose() << ", g^ = " << g.transpose());
      CHECK(g.head<3>().norm() < 1e-12 * (1.0 + F.norm()));
      if (t < 120.0) CHECK(std::abs(g[3]) > 1e-6);  // the manoeuvre does perturb the pitch row
    }
  }
}

TEST_CASE("robust stability: a level command has delta = 0 and (24) as its linearisation",
          "[robust_stability]") {
  const ScaledModel m = dc8();
  for (const FeedbackGains& gains : {printed_gains_feedback_only(), lqr_gains(m)}) {
    const ClosedLoopPerturbation loop(m, gains, std::make_shared<const LevelFlight>(130.0), 130.0);
    TheoremOptions o = coarse_options();
    o.r = 0.01;
    o.horizon_s = 20.0;
    const PerturbationSeries s = perturbation_series(loop, o);
    for (double delta : s.delta) CHECK(delta < 1e-12);
    CHECK(s.delta_level < 1e-12);
    // g^ vanishes to first order at 0: the Jacobian of F at trim is A_c.
    const Eigen::Matrix4d J = vector_field_jacobian(loop, 5.0, 1e-6);
    CHECK((J - loop.closed_loop_matrix()).norm() < 1e-7 * loop.closed_loop_matrix().norm());
    // Hence gamma is second order: proportional to r for small r (cubic terms are 13% at 0.01).
    TheoremOptions small = o, smaller = o;
    small.r = 1e-3;
    smaller.r = 1e-4;
    const double ratio = perturbation_series(loop, smaller).gamma_level /
                         perturbation_series(loop, small).gamma_level;
    CHECK(ratio == Approx(0.1).epsilon(0.02));
  }
}

TEST_CASE("robust stability: gamma at small r is the norm of the Jacobian of g^ at 0",
          "[robust_stability]") {
  const ScaledModel m = dc8();
  const ClosedLoopPerturbation loop(m, lqr_gains(m), noe(), 130.0);
  TheoremOptions o;
  o.r = 1e-6;
  o.time_step_s = 30.0;  // t = 0, 30, 60, 90, 120
  const PerturbationSeries s = perturbation_series(loop, o);
  TheoremOptions fixed_only = o;
  fixed_only.worst_linear_direction = false;
  const PerturbationSeries lower = perturbation_series(loop, fixed_only);
  REQUIRE(s.t.size() == 5);
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    const Eigen::Matrix4d J = vector_field_jacobian(loop, s.t[i], 1e-7) - loop.closed_loop_matrix();
    const double norm = Eigen::JacobiSVD<Eigen::Matrix4d>(J).singularValues()(0);
    INFO("t = " << s.t[i] << " s, ||J|| = " << norm);
    CHECK(s.gamma[i] == Approx(norm).epsilon(1e-3).margin(5e-5));
    CHECK(s.gamma_jacobian[i] == Approx(norm).epsilon(1e-3).margin(5e-5));
    // The fixed directions alone see less (a lower estimate), but not much less.
    CHECK(lower.gamma[i] <= s.gamma[i] * (1.0 + 1e-9));
    CHECK(lower.gamma[i] >= 0.5 * s.gamma[i]);
  }
  CHECK(s.gamma[1] > 1e-3);  // the manoeuvre shifts the linearisation away from (24)
}

TEST_CASE("robust stability: the ultimate bound against scalar systems solved by hand",
          "[robust_stability]") {
  // x' = -a x + g, |g| <= gamma |x| + delta, V = x^2: k_max = a, alpha = a - k, rho = e^c.
  const double a = 2.0;
  const LyapunovBounds b = scalar_bounds(a, 1.0);
  CHECK(admissible_k_max(b) == Approx(a));
  CHECK(decay_rate_alpha(b, 0.5) == Approx(1.5));
  // Constant gamma = k = 0.5, delta = 0.3: c = 0, b = delta / (a - k) = 0.2, which is exactly
  // the equilibrium of x' = -(a - k) x + delta, the worst case the lemma allows.
  GammaProfile flat{{0.0, 5.0, 10.0}, {0.5, 0.5, 0.5}, 0.5};
  const Assumption2Check tight = check_assumption2(b, flat, 0.3, 0.5, 1.0);
  REQUIRE(tight.holds);
  CHECK(tight.c == Approx(0.0).margin(1e-15));
  CHECK(*tight.ultimate_bound == Approx(0.2));
  double x = 0.0;  // Euler on x' = -(a - gamma) x + delta for 20 s
  for (int i = 0; i < 200000; ++i) x += 1e-4 * (-(a - 0.5) * x + 0.3);
  CHECK(x == Approx(*tight.ultimate_bound).epsilon(1e-6));
  // A triangular bump of height 0.3 on [1, 3] (area 0.3) on top of gamma = k = 0.5:
  // c = 0.3, rho = e^0.3, b = e^0.3 * 0.3 / 1.5 = 0.26997.
  GammaProfile bump{{0.0, 1.0, 2.0, 3.0, 10.0}, {0.5, 0.5, 0.8, 0.5, 0.5}, 0.5};
  const Assumption2Check bumped = check_assumption2(b, bump, 0.3, 0.5, 0.3);
  REQUIRE(bumped.holds);
  CHECK(bumped.c == Approx(0.3));
  CHECK(bumped.log_rho == Approx(0.3));
  CHECK(*bumped.ultimate_bound == Approx(std::exp(0.3) * 0.3 / 1.5));
  CHECK(*bumped.ultimate_bound == Approx(ultimate_bound(b, 1.5, 0.3, 0.3)));
  // b < r is the delta condition: with r = 0.25 < 0.26997 it fails, by the factor b / r.
  const Assumption2Check tight_ball = check_assumption2(b, bump, 0.3, 0.5, 0.25);
  CHECK_FALSE(tight_ball.holds);
  CHECK_THAT(tight_ball.failed_condition, Contains("sup delta"));
  CHECK(std::pow(10.0, tight_ball.log10_delta_excess) == Approx(0.26997 / 0.25).epsilon(1e-4));
  // A larger k trades alpha for c; the best k does at least as well as k = gamma_level.
  const Assumption2Check best = best_assumption2(b, bump, 0.3, 0.3);
  CHECK(*best.ultimate_bound <= *bumped.ultimate_bound * (1.0 + 1e-12));
  // The printed c (from 0) and the interval c differ when gamma dips below k first.
  GammaProfile dip{{0.0, 1.0, 2.0, 3.0, 4.0, 10.0}, {0.5, 0.2, 0.5, 0.8, 0.5, 0.5}, 0.5};
  const Assumption2Check dipped = check_assumption2(b, dip, 0.3, 0.5, 1.0);
  CHECK(dipped.c == Approx(0.3));
  CHECK(dipped.c_from_zero == Approx(0.0).margin(1e-15));
  // gamma_level above k_max: no k works.
  GammaProfile steep{{0.0, 1.0}, {2.5, 2.5}, 2.5};
  const Assumption2Check none = best_assumption2(b, steep, 0.3, 1.0);
  CHECK_FALSE(none.holds);
  CHECK_THAT(none.failed_condition, Contains("k < k_max"));
  CHECK_FALSE(check_assumption2(b, flat, 0.3, 0.4, 1.0).holds);  // k below gamma_level
}

TEST_CASE("robust stability: the NOE report is finite and says what fails", "[robust_stability]") {
  const ScaledModel m = dc8();
  for (const FeedbackGains& gains : {printed_gains_feedback_only(), lqr_gains(m)}) {
    const TheoremReport rep =
        evaluate_theorem(m, gains, noe(), 130.0, LqrWeights{}, coarse_options());
    REQUIRE(rep.assumption1);
    CHECK(rep.r_chosen);
    CHECK(rep.r > 0.0);
    CHECK(std::isfinite(rep.sup_delta));
    CHECK(rep.sup_delta > 0.0);
    CHECK(std::isfinite(rep.max_gamma));
    CHECK(std::isfinite(rep.max_gamma_jacobian));
    CHECK(std::isfinite(rep.best_k.alpha));
    CHECK(std::isfinite(rep.best_k.log_rho));
    CHECK(std::isfinite(rep.best_k.log10_delta_excess));
    CHECK(std::isfinite(rep.certificate.k_max));
    for (double g : rep.series.gamma) CHECK(std::isfinite(g));
    // The chosen r keeps k < k_max, so whatever fails is the delta condition.
    CHECK(rep.best_k.alpha > 0.0);
    CHECK(rep.assumption2 == rep.best_k.holds);
    if (!rep.assumption2) {
      CHECK_THAT(rep.failed_condition, Contains("sup delta"));
      CHECK_FALSE(rep.ultimate_bound_m);
    }
    REQUIRE(rep.radius_scan.size() == 1);
    CHECK(rep.radius_scan[0].r == 0.05);
    const nlohmann::json j = to_json(rep);
    CHECK(j.at("certificate").at("P_source") == rep.certificate.P_source);
    CHECK(j.at("best_k").at("holds") == rep.best_k.holds);
  }
}

TEST_CASE("robust stability: the largest height brackets the verdict", "[robust_stability]") {
  const ScaledModel m = dc8();
  const FeedbackGains gains = lqr_gains(m);
  TheoremOptions o = coarse_options();
  const HeightSearch search = largest_height_satisfying_assumption2(m, gains, NoeParameters{},
                                                                    130.0, LqrWeights{}, o, 1e-3);
  REQUIRE(search.height_m);
  REQUIRE(search.report);
  CHECK(search.report->assumption2);
  REQUIRE(search.report->ultimate_bound_m);
  // The bound lies inside the ball (b < r, in metres r g).
  CHECK(*search.report->ultimate_bound_m <= search.report->r * m.g);
  // Just above the height it fails, on the same ball.
  o.r = search.report->r;
  o.scan_radii.clear();
  const TheoremReport above =
      evaluate_theorem(m, gains, noe(*search.height_m * 1.01), 130.0, LqrWeights{}, o);
  CHECK_FALSE(above.assumption2);
}

TEST_CASE("robust stability: bad options are input errors", "[robust_stability]") {
  const ScaledModel m = dc8();
  TheoremOptions o = coarse_options();
  o.r = -1.0;
  CHECK_THROWS_AS(evaluate_theorem(m, printed_gains_feedback_only(), noe(), 130.0, LqrWeights{}, o),
                  InputError);
  o = coarse_options();
  o.radii_fraction = {1.5};
  CHECK_THROWS_WITH(
      evaluate_theorem(m, printed_gains_feedback_only(), noe(), 130.0, LqrWeights{}, o),
      Contains("radius fraction"));
  // A horizon inside the manoeuvre: the command is not level after it.
  o = coarse_options();
  o.horizon_s = 50.0;
  CHECK_THROWS_WITH(
      evaluate_theorem(m, printed_gains_feedback_only(), noe(), 130.0, LqrWeights{}, o),
      Contains("not level"));
  CHECK_THROWS_AS(evaluate_theorem(m, printed_gains_feedback_only(), nullptr, 130.0, LqrWeights{},
                                   coarse_options()),
                  InputError);
}
