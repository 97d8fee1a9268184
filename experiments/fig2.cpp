// `make fig2` / `make fig3`: feedback only (eqs (25)-(26)), speed step 100 -> 130 m/s with the NOE
// manoeuvre (43), printed gains and the suite's own LQR gains. Data for Figs 2 and 3.
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/simulation.hpp"
#include "experiment_common.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

struct Fig2Options {
  experiments::CommonOptions common;
  std::filesystem::path scenario;
  std::string gains_choice = "printed";
  double rtol = 1e-10;
  std::string integrator = "cvode_adams";
  std::string slips = "none";
};

void add_options(CLI::App& app, Fig2Options& o) {
  experiments::add_common_options(app, o.common, "fig2");
  experiments::add_scenario_option(app, o.scenario,
                                   std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios/fig2.json");
  app.add_option("--gains", o.gains_choice,
                 "pitch-loop gains of the run written to trajectory.csv: the paper's printed k or "
                 "the suite's LQR design (both are run and reported)")
      ->check(CLI::IsMember({"printed", "lqr"}))
      ->capture_default_str();
  experiments::add_number_option(app, "--rtol", o.rtol,
                                 "relative tolerance (default: the scenario's)", 1e-14, 1e-3);
  experiments::add_integrator_options(app, o.integrator);
  experiments::add_slips_option(app, o.slips);
}

// The scenario with what the command line changes in it; --smoke flies 2 s of it, and the
// scenario recorded with the results is the one flown.
Scenario fig2_scenario(const CLI::App& app, const Fig2Options& o) {
  experiments::ScenarioOverrides overrides;
  overrides.aircraft_file = o.common.aircraft_file;
  if (app.count("--integrator") > 0) overrides.integrator = o.integrator;
  if (app.count("--rtol") > 0) overrides.relative_tolerance = o.rtol;
  Scenario scenario = experiments::load_scenario(o.scenario, overrides);
  if (o.common.smoke) scenario.duration_s = 2.0;
  return scenario;
}

// The run of the other gain set: its metrics, or the error that stopped it (a divergence of the
// other gains is a result to report, not a reason to stop).
json other_gains_entry(const std::function<SimulationResult()>& run, SimulationResult& result) {
  try {
    result = run();
    return to_json(tracking_metrics(result));
  } catch (const SimulationError& e) {
    return {{"error", e.what()}};
  }
}

json lqr_design_json(const LqrDesign& design) {
  json entry = {{"care_relative_residual", design.care_relative_residual},
                {"closed_loop_eigenvalues_real", std::vector<double>()}};
  for (Eigen::Index i = 0; i < design.closed_loop_eigenvalues.size(); ++i) {
    entry["closed_loop_eigenvalues_real"].push_back(design.closed_loop_eigenvalues[i].real());
  }
  return entry;
}

// Errors below the divergence limit (every number finite and of sane size is checked on write).
void check_errors(const TrackingMetrics& metrics, const json& secondary, double limit_m,
                  const std::string& gains_choice) {
  const std::string limit_why = "the simulation's divergence limit";
  check_at_most(metrics.max_total_error_m, limit_m, "max total error (" + gains_choice + " gains)",
                "m", limit_why);
  if (!secondary.contains("error")) {
    check_at_most(secondary["max_total_error_m"].get<double>(), limit_m,
                  "max total error (other gains)", "m", limit_why);
  }
}

void print_gains_line(const std::string& label, const json& gains, const json& metrics) {
  fmt::print("  {:<8} k = [{:.5g}]: max total error {:.4g} m (|e_x| {:.4g} m, |e_z| {:.4g} m)\n",
             label, fmt::join(gains["k"].get<std::vector<double>>(), ", "),
             metrics["max_total_error_m"].get<double>(), metrics["max_abs_ex_m"].get<double>(),
             metrics["max_abs_ez_m"].get<double>());
}

void print_summary(const json& document, const json& secondary, const Fig2Options& o,
                   const SimulationResult& primary, double speed_before, double speed) {
  fmt::print("fig2: feedback only, speed step {} -> {} m/s, NOE, {} s\n", speed_before, speed,
             document["duration_s"].get<double>());
  print_gains_line(o.gains_choice, document["gains"], document);
  if (secondary.contains("error")) {
    fmt::print("  other gains: {}\n", secondary["error"].get<std::string>());
  } else {
    print_gains_line(o.gains_choice == "lqr" ? "printed" : "lqr", secondary["gains"], secondary);
  }
  if (document.contains("actuators")) {
    const json& a = document["actuators"];
    fmt::print(
        "  actuators: T/W from {:.3g} to {:.3g}, elevator up to {:.3g} deg; within the "
        "aircraft's limits: {}\n",
        a["min_thrust_to_weight"].get<double>(), a["peak_thrust_to_weight"].get<double>(),
        a["peak_elevator_deg"].get<double>(), a["feasible"].get<bool>() ? "yes" : "no");
  }
  const std::string integrator = document["scenario"]["integrator"]["name"].get<std::string>();
  fmt::print("  paper (Fig 2): 12 m. {}: {} steps, {} rhs evaluations\n",
             integrator.starts_with("cvode") ? "CVODE" : integrator, primary.statistics.steps,
             primary.statistics.rhs_evaluations);
  fmt::print("  wrote {}\n", o.common.out.string());
}

// Everything is computed and checked before anything is written, and the folder is replaced as
// a whole: a failed run leaves the old set as it was.
void write_results(ResultFolder& folder, const json& document, const SimulationResult& primary,
                   const SimulationResult& secondary, bool primary_is_lqr, const Plant& plant) {
  check_numbers_sane(document, "metrics.json");
  const CsvTable primary_table = trajectory_table(primary);
  check_numbers_sane(primary_table, "trajectory.csv");
  const std::string secondary_name =
      primary_is_lqr ? "trajectory_printed.csv" : "trajectory_lqr.csv";
  std::optional<CsvTable> secondary_table;
  if (!secondary.samples.empty()) {
    secondary_table = trajectory_table(secondary);
    check_numbers_sane(*secondary_table, secondary_name);
  }
  primary_table.write(folder.file("trajectory.csv"));
  if (secondary_table) secondary_table->write(folder.file(secondary_name));
  if (plant.gusts()) {  // the turbulence of the scenario, beside the trajectory
    std::vector<double> times;
    for (const TrajectorySample& sample : primary.samples) times.push_back(sample.t);
    gust_table(*plant.gusts(), times).write(folder.file("gusts.csv"));
  }
  write_json(folder.file("metrics.json"), with_provenance(document));
  folder.commit();
}

void run_fig2(const CLI::App& app, const Fig2Options& o) {
  ResultFolder folder(o.common.out, "fig2");  // before the work: a bad --out fails at once
  Scenario scenario = fig2_scenario(app, o);
  // The controller's model: the printed slips, if any, on the design aircraft's constants.
  scenario.design_slips = parse_slips(o.slips);
  const ScaledModel model = design_model(scenario);
  // The paper's case: a speed step from 100 m/s (the start) to 130 m/s (the design speed).
  const double speed_before = start_airspeed_mps(scenario), speed = design_airspeed_mps(scenario);
  const NominalSystem nominal = nominal_system(model, speed);
  // The paper's case starts in the aircraft's own level trim (eqs (6)-(10)), whatever the
  // controller assumes.
  const State start = initial_state(scenario);
  const std::shared_ptr<const Command> command = scenario.command;
  const Plant plant = flown_plant(scenario);  // the paper's: the design aircraft, ideal actuators
  SimulationOptions simulation = simulation_options(scenario);

  const FeedbackGains printed = printed_gains_feedback_only();
  FeedbackGains lqr = printed;
  const LqrDesign design = design_pitch_loop(nominal);
  lqr.k = design.K.row(0).transpose();
  const DesignContext context = design_context(scenario);
  auto run = [&](const FeedbackGains& gains) {
    const auto controller = registered_controller("feedback_only", to_json(gains)).make(context);
    return simulate_closed_loop(plant, *controller, start, simulation);
  };
  const bool primary_is_lqr = o.gains_choice == "lqr";
  const SimulationResult primary = run(primary_is_lqr ? lqr : printed);
  const FeedbackGains& secondary_gains = primary_is_lqr ? printed : lqr;
  SimulationResult secondary_result;
  json secondary = other_gains_entry([&] { return run(secondary_gains); }, secondary_result);
  secondary["gains"] = to_json(secondary_gains);

  const TrackingMetrics metrics = tracking_metrics(primary);
  json document = to_json(metrics);
  document["model"] = to_json(model);
  document["slips"] = to_json(model.slips);
  document["gains"] = to_json(primary_is_lqr ? lqr : printed);
  document["gains_source"] = o.gains_choice;
  const State initial_si = state_to_si(start, model.g);
  document["initial_state_SI"] = std::vector<double>(initial_si.data(), initial_si.data() + 6);
  document["command"] = command->describe();
  document["nominal"] = to_json(nominal);
  document["duration_s"] = simulation.duration_s;
  document["ode"] = {{"relative_tolerance", simulation.ode.relative_tolerance},
                     {"statistics", to_json(primary.statistics)}};
  document["scenario"] = to_json(scenario);
  document[primary_is_lqr ? "printed_gains" : "lqr_gains"] = secondary;
  if (plant.actuators().limits) {
    // What a DC-8 could not do: the run is the paper's, with ideal actuators.
    document["actuator_limits"] = to_json(*plant.actuators().limits);
    document["actuators"] = to_json(actuator_report(primary, *plant.actuators().limits));
  }
  document["lqr_design"] = lqr_design_json(design);
  check_errors(metrics, secondary, simulation.max_tracking_error_m, o.gains_choice);
  write_results(folder, document, primary, secondary_result, primary_is_lqr, plant);
  print_summary(document, secondary, o, primary, speed_before, speed);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fig 2 and 3: NOE manoeuvre with feedback control only", "fig2"};
  Fig2Options options;
  add_options(app, options);
  return ctol::experiments::run_experiment(argc, argv, app, [&] { run_fig2(app, options); });
}
