// Iterative learning control: the norm-optimal update against its lifted form, the iteration on
// a linear system whose converged input is known exactly, the Q filter and the learned signal;
// and the registered controller on the DC-8: trial 0 is the paper's run, the learning reaches the
// stable inversion's error from the trim and goes far below it on a perturbed aircraft, and a
// context without a plant is refused.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <vector>

#include <Eigen/Dense>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/learning_update.hpp"
#include "ctol/controllers/iterative_learning.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/studies/ilc_study.hpp"
#include "ctol/studies/robustness_study.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

const std::filesystem::path kScenarios = std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios";

// A stable, minimum phase two-state system with one input and one output, held over 0.1 s.
LearningModel small_model(double gain = 1.0, double pole = 1.5) {
  Eigen::MatrixXd A(2, 2), B(2, 1), C(1, 2);
  A << 0.0, 1.0, -2.0 * pole, -(1.0 + pole);
  B << 0.0, gain;
  C << 1.0, 0.3;
  return discretise(A, B, C, 0.1);
}

// The lifted matrix of a linear map of signals (the Q filter), column by column.
Eigen::MatrixXd lifted_filter(std::size_t n, double cutoff_hz, double step_s) {
  Eigen::MatrixXd Q(n, n);
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<double> unit(n, 0.0);
    unit[j] = 1.0;
    const std::vector<double> out = zero_phase_lowpass(unit, cutoff_hz, step_s);
    for (std::size_t i = 0; i < n; ++i) Q(i, j) = out[i];
  }
  return Q;
}

double max_error_of(const Flight& flight) {
  return tracking_metrics(*flight.result).max_total_error_m;
}

Flight fly_method(const Scenario& scenario, const std::string& method, const json& parameters) {
  return fly(make_run(scenario, registered_controller(method, parameters)));
}

}  // namespace

TEST_CASE("learning update: the held model of x' = -a x + u is exp(-a h) and (1 - exp(-a h))/a",
          "[iterative_learning]") {
  const double a = 2.5, h = 0.2;
  const LearningModel m = discretise(Eigen::MatrixXd::Constant(1, 1, -a),
                                     Eigen::MatrixXd::Ones(1, 1), Eigen::MatrixXd::Ones(1, 1), h);
  CHECK(m.Phi(0, 0) == Approx(std::exp(-a * h)).epsilon(1e-14));
  CHECK(m.Gamma(0, 0) == Approx((1.0 - std::exp(-a * h)) / a).epsilon(1e-14));
  CHECK_THROWS_AS(discretise(Eigen::MatrixXd::Ones(2, 2), Eigen::MatrixXd::Ones(1, 1),
                             Eigen::MatrixXd::Ones(1, 2), h),
                  InputError);
}

TEST_CASE("learning update: the Riccati recursion gives the lifted norm-optimal update",
          "[iterative_learning]") {
  // Three states, two inputs, two outputs, 15 steps: du = -(G'WG + R + S)^-1 (G'W e + S u).
  Eigen::MatrixXd A(3, 3), B(3, 2), C(2, 3);
  A << -1.0, 0.5, 0.0, -0.3, -2.0, 1.0, 0.0, 0.4, -0.7;
  B << 1.0, 0.0, 0.2, 1.0, 0.0, 0.5;
  C << 1.0, 0.0, 0.3, 0.0, 1.0, -0.2;
  const LearningModel model = discretise(A, B, C, 0.05);
  const std::size_t N = 15;
  Eigen::Matrix2d W, R, S;
  W << 2.0, 0.3, 0.3, 1.0;
  R << 0.01, 0.0, 0.0, 0.02;
  S << 0.003, 0.001, 0.001, 0.002;
  const NormOptimalUpdate update(model, N, W, R, S);
  Eigen::MatrixXd error(2, N + 1), input(2, N);
  for (std::size_t k = 0; k <= N; ++k) {
    error(0, k) = std::sin(0.7 * k) + 0.1 * k;
    error(1, k) = std::cos(0.3 * k * k);
    if (k < N) {
      input(0, k) = 0.2 * k - 1.0;
      input(1, k) = std::sin(1.3 * k);
    }
  }
  const Eigen::MatrixXd G = lifted_response(model, N);
  Eigen::MatrixXd Wb = Eigen::MatrixXd::Zero(2 * N, 2 * N), Rb = Wb, Sb = Wb;
  for (std::size_t k = 0; k < N; ++k) {
    Wb.block(2 * k, 2 * k, 2, 2) = W;
    Rb.block(2 * k, 2 * k, 2, 2) = R;
    Sb.block(2 * k, 2 * k, 2, 2) = S;
  }
  const Eigen::VectorXd e = error.rightCols(N).reshaped();  // samples 1..N, sample-major
  const Eigen::VectorXd u = input.reshaped();
  const Eigen::VectorXd expected =
      -(G.transpose() * Wb * G + Rb + Sb).ldlt().solve(G.transpose() * Wb * e + Sb * u);
  const Eigen::VectorXd got = update(error, input).reshaped();
  CHECK((got - expected).norm() <= 1e-10 * expected.norm());
  // Without the input the penalty pulls towards zero.
  const Eigen::VectorXd from_rest =
      -(G.transpose() * Wb * G + Rb + Sb).ldlt().solve(G.transpose() * Wb * e);
  CHECK((update(error).reshaped() - from_rest).norm() <= 1e-10 * from_rest.norm());
  CHECK_THROWS_AS(NormOptimalUpdate(model, N, W, -R - S, S), InputError);
  CHECK_THROWS_AS(update(Eigen::MatrixXd::Zero(2, N)), InputError);
}

TEST_CASE("learning update: on an exact model without Q the error falls to zero, every trial",
          "[iterative_learning]") {
  // A plant that is the model: e_j = e_0 + G u_j, converged input -G^-1 e_0.
  const LearningModel model = small_model();
  const std::size_t N = 40;
  const Eigen::MatrixXd G = lifted_response(model, N);
  Eigen::VectorXd e0(N);
  for (std::size_t k = 0; k < N; ++k) e0[k] = std::sin(0.2 * (k + 1)) + 0.5;
  const NormOptimalUpdate update(model, N, Eigen::MatrixXd::Ones(1, 1),
                                 Eigen::MatrixXd::Constant(1, 1, 1e-3),
                                 Eigen::MatrixXd::Zero(1, 1));
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N);
  double last = e0.norm();
  for (int j = 0; j < 60; ++j) {
    const Eigen::VectorXd e = e0 + G * u;
    Eigen::MatrixXd error(1, N + 1);
    error(0, 0) = 0.0;
    error.rightCols(N) = e.transpose();
    u += update(error, u.transpose()).transpose();
    const double now = (e0 + G * u).norm();
    CHECK(now < last);  // monotone in the norm the update minimises
    last = now;
  }
  const Eigen::VectorXd exact = -G.triangularView<Eigen::Lower>().solve(e0);
  CHECK((u - exact).norm() <= 1e-6 * exact.norm());
  CHECK(last <= 1e-6 * e0.norm());
}

TEST_CASE(
    "learning update: with Q, S and a wrong model the iteration converges to its known "
    "fixed point",
    "[iterative_learning]") {
  // Learned on one model, flown on another (20 % more gain, another pole): the fixed point of
  // u <- Q (u - H^-1 (G' W e(u) + S u)), e(u) = e_0 + G_true u, H = G' W G + R + S, is
  // u* = -(I - Q (I - H^-1 (G' W G_true + S)))^-1 Q H^-1 G' W e_0.
  const LearningModel model = small_model();
  const LearningModel truth = small_model(1.2, 1.2);
  const std::size_t N = 60;
  const double r = 1e-3, s = 1e-3, cutoff = 1.5;
  const Eigen::MatrixXd G = lifted_response(model, N);
  const Eigen::MatrixXd Gt = lifted_response(truth, N);
  const Eigen::MatrixXd Q = lifted_filter(N, cutoff, model.step_s);
  Eigen::VectorXd e0(N);
  for (std::size_t k = 0; k < N; ++k) e0[k] = std::cos(0.15 * (k + 1)) - 0.2;
  const NormOptimalUpdate update(model, N, Eigen::MatrixXd::Ones(1, 1),
                                 Eigen::MatrixXd::Constant(1, 1, r),
                                 Eigen::MatrixXd::Constant(1, 1, s));
  Eigen::VectorXd u = Eigen::VectorXd::Zero(N);
  for (int j = 0; j < 300; ++j) {
    Eigen::MatrixXd error(1, N + 1);
    error(0, 0) = 0.0;
    error.rightCols(N) = (e0 + Gt * u).transpose();
    const Eigen::VectorXd next = u + update(error, u.transpose()).transpose();
    const std::vector<double> filtered =
        zero_phase_lowpass(std::vector<double>(next.data(), next.data() + N), cutoff, 0.1);
    u = Eigen::Map<const Eigen::VectorXd>(filtered.data(), static_cast<Eigen::Index>(N));
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(N, N);
  const Eigen::MatrixXd H = G.transpose() * G + (r + s) * I;
  const Eigen::MatrixXd Hinv = H.inverse();
  const Eigen::VectorXd fixed = -(I - Q * (I - Hinv * (G.transpose() * Gt + s * I)))
                                     .lu()
                                     .solve(Q * Hinv * G.transpose() * e0);
  CHECK((u - fixed).norm() <= 1e-8 * fixed.norm());
  CHECK((e0 + Gt * u).norm() < 0.2 * e0.norm());  // and it has learned most of the error
}

TEST_CASE("learning update: the Q filter has no phase, passes what is slow and halves the cutoff",
          "[iterative_learning]") {
  const double h = 0.01, fc = 2.0;
  const std::size_t n = 4000;
  const std::vector<double> constant(n, 3.25);
  for (const double v : zero_phase_lowpass(constant, fc, h))
    CHECK(v == Approx(3.25).epsilon(1e-12));
  // A sine: its amplitude in the middle times |H|^2 = 1 / (1 + (f/fc)^4) of the prewarped
  // Butterworth, no shift.
  for (const double f : {0.2, 2.0, 6.0}) {
    std::vector<double> x(n);
    for (std::size_t k = 0; k < n; ++k) x[k] = std::sin(2.0 * std::numbers::pi * f * k * h);
    const std::vector<double> y = zero_phase_lowpass(x, fc, h);
    const double warp = std::tan(std::numbers::pi * f * h) / std::tan(std::numbers::pi * fc * h);
    const double gain = 1.0 / (1.0 + std::pow(warp, 4));
    for (std::size_t k = n / 4; k < 3 * n / 4; k += 37) {
      CHECK(y[k] == Approx(gain * x[k]).margin(1e-6));
    }
  }
  // An impulse in the middle spreads symmetrically.
  std::vector<double> impulse(2001, 0.0);
  impulse[1000] = 1.0;
  const std::vector<double> spread = zero_phase_lowpass(impulse, fc, h);
  for (std::size_t k = 1; k < 200; ++k) {
    CHECK(spread[1000 - k] == Approx(spread[1000 + k]).margin(1e-14));
  }
  CHECK_THROWS_AS(zero_phase_lowpass(constant, 50.0, h), InputError);
  CHECK_THROWS_AS(zero_phase_lowpass(constant, 0.0, h), InputError);
}

TEST_CASE("learning update: the learned signal passes its points and is C2 between them",
          "[iterative_learning]") {
  std::vector<double> values;
  for (int k = 0; k < 50; ++k) values.push_back(std::sin(0.3 * k) + 0.01 * k * k);
  const SampledSignal u(1.0, 0.1, values);
  for (int k = 0; k < 50; ++k)
    CHECK(u.at(1.0 + (k + 0.5) * 0.1) == Approx(values[k]).margin(1e-12));
  // Second differences across a point and inside an interval agree (no jump of u'').
  const double d = 1e-4;
  const auto second = [&](double t) {
    return (u.at(t + d) - 2.0 * u.at(t) + u.at(t - d)) / (d * d);
  };
  for (int k = 2; k < 48; ++k) {
    const double t = 1.0 + (k + 0.5) * 0.1;
    CHECK(second(t - 1e-3) == Approx(second(t + 1e-3)).margin(0.1));
  }
  // A line is reproduced everywhere, and beyond the ends held after half a step.
  const SampledSignal line(0.0, 0.5, {1.0, 2.0, 3.0, 4.0});
  CHECK(line.at(1.0) == Approx(2.5));
  CHECK(line.at(0.0) == Approx(0.5));
  CHECK(line.at(-10.0) == Approx(0.5));
  CHECK(line.at(100.0) == Approx(4.5));
  CHECK(line.max_abs() == 4.0);
}

TEST_CASE("iterative learning: trial 0 is the paper's feedforward_feedback run, bit for bit",
          "[iterative_learning]") {
  const Scenario fig6 = read_scenario_file(kScenarios / "fig6.json");
  const Flight paper = fly_method(fig6, "feedforward_feedback", json::object());
  const Flight trial0 = fly_method(fig6, "iterative_learning", {{"trials", 0}});
  REQUIRE(paper.result);
  REQUIRE(trial0.result);
  REQUIRE(paper.result->samples.size() == trial0.result->samples.size());
  for (std::size_t k = 0; k < paper.result->samples.size(); k += 97) {
    CHECK(paper.result->samples[k].state == trial0.result->samples[k].state);
  }
  CHECK(max_error_of(paper) == max_error_of(trial0));
}

TEST_CASE(
    "iterative learning: on the nominal aircraft from the trim it reaches 1.1x the stable "
    "inversion's error within 10 trials",
    "[iterative_learning]") {
  const Scenario fig6 = read_scenario_file(kScenarios / "fig6.json");
  const double stable_inversion = max_error_of(fly_method(fig6, "feedforward_feedback", {}));
  const LearningOutcome outcome = learn_feedforward(design_context(fig6), [] {
    LearningSettings s;
    s.start = LearningStart::trim;
    return s;
  }());
  REQUIRE(outcome.trials.size() == 10);
  CHECK(outcome.next_trial == 10);
  CHECK_FALSE(outcome.stopped);
  CHECK(outcome.trials[0].max_total_error_m > 10.0);  // feedback only, with the trim's theta
  CHECK(outcome.trials[1].max_total_error_m < 0.01 * outcome.trials[0].max_total_error_m);
  for (std::size_t j = 1; j < 10; ++j) {
    CHECK(outcome.trials[j].max_total_error_m <= 1.1 * stable_inversion);
  }
  // The registered controller's run is trial 10.
  const double run = max_error_of(fly_method(fig6, "iterative_learning", {{"start", "trim"}}));
  CHECK(run <= 1.1 * stable_inversion);
}

TEST_CASE("iterative learning: on a perturbed aircraft it goes far below the stable inversion",
          "[iterative_learning]") {
  // Robustness case 501: sample 0 of sigma 10 %, whose feedforward_feedback error is 1.9 m.
  const RobustnessStudy robustness(RobustnessSettings{});
  const auto command = std::make_shared<const NoeManeuver>(RobustnessSettings{}.noe);
  Scenario s = scenario_in_code("perturbed", dc8_default(), "dc8", command, 120.0);
  s.flown_aircraft = robustness.aircraft_of(501);
  s.initial_state = InitialStateKind::trim;
  const double stable_inversion = max_error_of(fly_method(s, "feedforward_feedback", {}));
  CHECK(stable_inversion > 1.0);
  const double learned = max_error_of(fly_method(s, "iterative_learning", {}));
  CHECK(learned < 0.05 * stable_inversion);
  // Fewer trials learn less, none learns nothing.
  CHECK(max_error_of(fly_method(s, "iterative_learning", {{"trials", 1}})) < stable_inversion);
}

TEST_CASE("iterative learning: no plant, bad parameters and a trial that fails",
          "[iterative_learning]") {
  const Scenario fig6 = read_scenario_file(kScenarios / "fig6.json");
  DesignContext in_code = design_context(fig6);
  in_code.fly_trial = nullptr;
  CHECK_THROWS_AS(make_controller("iterative_learning", in_code, json::object()), DesignError);
  CHECK_THROWS_WITH(make_controller("iterative_learning", design_context(fig6), {{"trials", 2.5}}),
                    Catch::Contains("parameters.trials"));
  CHECK_THROWS_WITH(make_controller("iterative_learning", design_context(fig6),
                                    {{"q_cutoff_hz", 60.0}, {"trials", 1}}),
                    Catch::Contains("parameters.q_cutoff_hz"));
  CHECK_THROWS_AS(make_controller("iterative_learning", design_context(fig6), {{"trials", 101}}),
                  ParameterError);
  // A trial runner whose flight stops: learning stops there, and keeps the last corrections that
  // flew to the end (none here).
  DesignContext failing = design_context(fig6);
  failing.fly_trial = [](const Controller&) {
    TrialFlight f;
    f.output_step_s = 0.01;
    f.end_s = 1.0;
    f.error_x_m = {0.0};
    f.error_z_m = {0.0};
    f.failure = "diverged";
    f.failed_at_s = 0.0;
    return f;
  };
  const LearningOutcome outcome = learn_feedforward(failing, LearningSettings{});
  CHECK(outcome.trials.size() == 1);
  REQUIRE(outcome.stopped);
  CHECK_THAT(*outcome.stopped, Catch::Contains("trial 0 stopped"));
  CHECK(outcome.next_trial == 0);
  CHECK_FALSE(outcome.controller->correction_z());
}

TEST_CASE("ilc study: rows per trial, the table and the summary", "[iterative_learning]") {
  const IlcStudy study(ilc_smoke_settings());
  REQUIRE(study.case_count() == 8);
  std::vector<json> rows;
  for (std::size_t i = 0; i < study.case_count(); ++i) rows.push_back(study.compute_row(i));
  for (const json& row : rows) CHECK(row.at("trials").size() == 3);  // trials 0..2
  // Trial 0 from the stable inversion is the reference of its aircraft and actuators.
  const json summary = study.summary(rows);
  const json& nominal = summary.at("nominal").at("ideal").at("stable_inversion");
  CHECK(nominal.at("max_total_error_m")[0] == nominal.at("stable_inversion_max_total_error_m"));
  const std::string table = study.table(rows);
  CHECK(std::count(table.begin(), table.end(), '\n') == 1 + 8 * 3);
  CHECK(ilc_settings_from_json(study.settings()).trials == 2);
  CHECK_THROWS_AS(IlcStudy([] {
                    IlcStudySettings s = ilc_smoke_settings();
                    s.sigmas = {0.3};
                    return s;
                  }()),
                  InputError);
}
