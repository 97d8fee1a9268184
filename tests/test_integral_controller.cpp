// The integral controller: the augmented LQR, its nominal run beside the paper's feedforward +
// feedback, the offset it removes under model error, its anti-windup; the scenario field
// "disturbance"; and the turbulence study's rows and files.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/control/integral_tracking_controller.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/model/perturbation.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/simulation/simulation.hpp"
#include "ctol/studies/turbulence_study.hpp"
#include "program_runs.hpp"
#include "temporary_folder.hpp"

namespace fs = std::filesystem;
using namespace ctol;
using nlohmann::json;

namespace {

constexpr double kSpeed = 130.0;

DesignContext paper_context(std::shared_ptr<const Command> command) {
  const ScaledModel design = scale(dc8_default());
  DesignContext c{.design_model = design, .command = command, .airspeed_mps = kSpeed};
  c.feedforward = feedforward_reference(design, command, kSpeed);
  return c;
}

std::shared_ptr<const Command> paper_noe() {
  return std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = kSpeed, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = kSpeed});
}

double max_error(const Plant& plant, const Controller& controller, const State& start,
                 double duration) {
  SimulationOptions options;
  options.duration_s = duration;
  return tracking_metrics(simulate_closed_loop(plant, controller, start, options))
      .max_total_error_m;
}

}  // namespace

TEST_CASE("integral controller: the augmented LQR is stable and tends to the paper's LQR",
          "[integral]") {
  const NominalSystem nominal = nominal_system(scale(dc8_default()), kSpeed);
  const IntegralDesign design =
      design_integral_gains(nominal, printed_gains_with_feedforward(), 0.5);
  for (int i = 0; i < design.lqr.closed_loop_eigenvalues.size(); ++i) {
    CHECK(design.lqr.closed_loop_eigenvalues[i].real() < 0.0);
  }
  CHECK(design.gains.k_integral_z != 0.0);
  // A vanishing weight on the integral leaves the paper's 4-state design.
  const IntegralDesign faint =
      design_integral_gains(nominal, printed_gains_with_feedforward(), 1e-9);
  const Eigen::Vector4d k = lqr_k(nominal);
  CHECK((faint.gains.feedback.k - k).norm() < 1e-3 * k.norm());
  CHECK_THROWS_AS(design_integral_gains(nominal, printed_gains_with_feedforward(), 0.0),
                  InputError);
}

TEST_CASE("integral controller: on the nominal aircraft within millimetres of the paper's",
          "[integral]") {
  const auto command = paper_noe();
  const DesignContext context = paper_context(command);
  const auto paper = make_controller("feedforward_feedback", context, json::object());
  const auto integral = make_controller("feedforward_feedback_integral", context, json::object());
  REQUIRE(integral->state_size() == 2);
  const Plant plant(dc8_default());
  const State start = trim_level_flight(plant.model(), kSpeed).state;
  const double e_paper = max_error(plant, *paper, start, 120.0);
  const double e_integral = max_error(plant, *integral, start, 120.0);
  INFO("paper " << e_paper << " m, integral " << e_integral << " m");
  CHECK(std::abs(e_integral - e_paper) < 0.005);
}

TEST_CASE("integral controller: removes the offset a lift error leaves", "[integral]") {
  // Level flight on an aircraft whose CL0 is 10 % above the design's: the paper's loop holds
  // a height offset, the integrator takes it out.
  const auto command = std::make_shared<const LevelFlight>(kSpeed);
  const DesignContext context = paper_context(command);
  const auto paper = make_controller("feedforward_feedback", context, json::object());
  const auto integral = make_controller("feedforward_feedback_integral", context, json::object());
  AerodynamicFactors factors;
  factors.fill(1.0);
  factors[1] = 1.1;  // CL0
  const Plant plant(perturb(dc8_default(), factors, "test"));
  const State start = trim_level_flight(scale(dc8_default()), kSpeed).state;
  SimulationOptions options;
  options.duration_s = 300.0;
  const SimulationResult a = simulate_closed_loop(plant, *paper, start, options);
  const SimulationResult b = simulate_closed_loop(plant, *integral, start, options);
  const double g = plant.model().g;
  const double offset_paper = std::abs(error_z_m(a.samples.back(), g));
  const double offset_integral = std::abs(error_z_m(b.samples.back(), g));
  INFO("e_z at 300 s: paper " << offset_paper << " m, integral " << offset_integral << " m");
  CHECK(offset_paper > 0.05);
  CHECK(offset_integral < 0.02 * offset_paper);
  for (const TrajectorySample& sample : b.samples) {  // the slowest pole of the augmented loop
    if (sample.t == 150.0) INFO("e_z at 150 s, integral: " << error_z_m(sample, g) << " m");
  }
}

TEST_CASE("integral controller: conditional integration stops the integrators", "[integral]") {
  const auto command = std::make_shared<const LevelFlight>(kSpeed);
  DesignContext context = paper_context(command);
  State s = trim_level_flight(context.design_model, kSpeed).state;
  s[state_index::z] += 1.0;  // 9.8 m above the command
  const Measurement m = measure(s);
  std::vector<double> own = {0.0, 0.0}, rate = {0.0, 0.0};
  const auto free = make_controller("feedforward_feedback_integral", context, json::object());
  free->evaluate(0.0, m, command->at(0.0), own, rate);
  CHECK(rate[0] == Approx(1.0));  // xi_z' = e_z
  CHECK(rate[1] == 0.0);          // no horizontal integrator by default
  // At the bound of its share, pushed further out: held.
  const auto gains = dynamic_cast<const IntegralTrackingController&>(*free).gains();
  const double bound = free->parameters().at("integral_limit_g").get<double>();
  own[0] = 1.01 * bound / std::abs(gains.k_integral_z);  // e_z > 0 drives xi_z further out
  free->evaluate(0.0, m, command->at(0.0), own, rate);
  CHECK(rate[0] == 0.0);
  own[0] = -own[0];  // the same error brings it back in
  free->evaluate(0.0, m, command->at(0.0), own, rate);
  CHECK(rate[0] == Approx(1.0));
  // Thrust beyond the limits it knows of: held.
  own[0] = 0.0;
  ActuatorLimits tight = dc8_actuator_limits();
  tight.thrust_to_weight_max = 1e-3;
  context.limits = tight;
  const auto limited = make_controller("feedforward_feedback_integral", context, json::object());
  limited->evaluate(0.0, m, command->at(0.0), own, rate);
  CHECK(rate[0] == 0.0);
}

TEST_CASE("scenarios: the disturbance field is read strictly", "[scenarios][turbulence]") {
  const fs::path folder = fs::path(CTOL_SOURCE_DIR) / "scenarios";
  const Scenario gusty = read_scenario_file(folder / "fig6_turbulence.json");
  CHECK(gusty.disturbance.intensity == TurbulenceIntensity::moderate);
  REQUIRE(flown_plant(gusty).gusts() != nullptr);
  CHECK(to_json(gusty).at("disturbance").at("intensity") == "moderate");
  const json good = read_scenario_document(folder / "fig6_turbulence.json");
  const Scenario still = read_scenario_file(folder / "fig6.json");
  CHECK(flown_plant(still).gusts() == nullptr);
  CHECK_FALSE(to_json(still).contains("disturbance"));
  auto refused_at = [&](const std::string& pointer, const json& value) -> std::string {
    json d = good;
    d[json::json_pointer(pointer)] = value;
    try {
      scenario_from_json(d, folder / "test.json");
    } catch (const ScenarioError& e) {
      return e.path();
    }
    return "accepted";
  };
  CHECK(refused_at("/disturbance/intensity", "strong") == "disturbance.intensity");
  CHECK(refused_at("/disturbance/seed", 1.5) == "disturbance.seed");
  CHECK(refused_at("/disturbance/seed", -1) == "disturbance.seed");
  CHECK(refused_at("/disturbance/height_above_ground_m", 500.0) ==
        "disturbance.height_above_ground_m");
  CHECK(refused_at("/disturbance/colour", "red") == "disturbance.colour");
  CHECK(refused_at("/disturbance", "light") == "disturbance");
  CHECK(refused_at("/disturbance/intensity", "none") == "accepted");
}

TEST_CASE("turbulence study: rows from the case index alone, gust files of the first seeds",
          "[turbulence][studies]") {
  TurbulenceSettings s;
  s.seeds = 2;
  s.intensities = {TurbulenceIntensity::severe};
  s.methods = {"feedforward_feedback", "feedforward_feedback_integral"};
  s.noe = {.speed_mps = kSpeed, .height_m = 50.0, .duration_s = 10.0, .speed_before_mps = kSpeed};
  const TurbulenceStudy study(s);
  REQUIRE(study.case_count() == 3);
  CHECK(study.disturbance_of(0).intensity == TurbulenceIntensity::none);
  CHECK(study.disturbance_of(2).seed == 2);
  const json row = study.compute_row(2);
  CHECK(row == study.compute_row(2));
  CHECK(row.at("intensity") == "severe");
  CHECK(row.at("runs").at("feedforward_feedback").at("class") == "ok");
  std::vector<json> rows = {study.compute_row(0), study.compute_row(1), row};
  const json summary = study.summary(rows);
  CHECK(summary.at("per_intensity").at("feedforward_feedback").at(0).at("runs") == 2);
  CHECK(summary.at("still_air").contains("feedforward_feedback_integral"));
  const auto files = study.extra_files(rows);
  REQUIRE(files.size() == 1);
  CHECK(files[0].first == "gusts_severe_seed1.csv");
  CHECK(files[0].second.starts_with("t_s,u_g_mps,w_g_mps\n"));
  CHECK(turbulence_settings_from_json(to_json(s)).seeds == 2);
  // Turbulence makes the error larger than in still air.
  CHECK(row.at("runs").at("feedforward_feedback").at("max_total_error_m").get<double>() >
        rows[0].at("runs").at("feedforward_feedback").at("max_total_error_m").get<double>());
}

TEST_CASE("fig6 writes the gusts of a scenario in turbulence beside its trajectories",
          "[scenarios][turbulence]") {
  const TemporaryFolder scratch;
  const fs::path scenario = fs::path(CTOL_SOURCE_DIR) / "scenarios" / "fig6_turbulence.json";
  const auto run = test_support::run_shell(
      scratch.path(), std::string(CTOL_BINARY_DIR) + "/fig6 --smoke --scenario " +
                          scenario.string() + " --out " + (scratch.path() / "out").string());
  REQUIRE(run.exit_code == 0);
  const std::string gusts = test_support::read_text(scratch.path() / "out" / "gusts.csv");
  CHECK(gusts.starts_with("t_s,u_g_mps,w_g_mps\n0,"));
  CHECK(std::count(gusts.begin(), gusts.end(), '\n') == 202);  // header and 0 to 2 s by 0.01 s
}
