// `make fig6` / `make fig7`: the two-degrees-of-freedom controller (44), feedforward from the
// stable inversion plus feedback, on the NOE manoeuvre at 130 m/s. Three runs:
//   paper_initial_state       (0, 130 m/s, 0, 0, 0.0227 rad, 0) as printed;
//   exact_initial_state       (0, 0, 0, eta_s(0)), where the paper's result 1 says tracking is
//   exact; feedback_only_same_gains  the printed initial state and gains without the feedforward.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/simulation.hpp"
#include "experiment_common.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

struct Fig6Options {
  experiments::CommonOptions common;
  std::filesystem::path scenario;
  NoeParameters noe;
  double rtol = 1e-10;
  std::string integrator = "cvode_adams";
  std::string gains_choice = "printed";
  std::string slips = "none";
};

void add_options(CLI::App& app, Fig6Options& o) {
  experiments::add_common_options(app, o.common, "fig6");
  experiments::add_scenario_option(app, o.scenario,
                                   std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios/fig6.json");
  experiments::add_noe_options(app, o.noe);
  experiments::add_number_option(app, "--rtol", o.rtol,
                                 "relative tolerance (default: the scenario's)", 1e-14, 1e-3);
  experiments::add_integrator_options(app, o.integrator);
  app.add_option("--gains", o.gains_choice, "pitch-loop gains k: printed or the suite's LQR design")
      ->check(CLI::IsMember({"printed", "lqr"}))
      ->capture_default_str();
  experiments::add_slips_option(app, o.slips);
}

// The scenario with what the command line changes in it. Fig 6 runs from both the paper's and
// the exact start, so the scenario must start at one of them. --smoke flies 2 s of it, and the
// scenario recorded with the results is the one flown.
Scenario fig6_scenario(const CLI::App& app, const Fig6Options& o) {
  experiments::ScenarioOverrides overrides;
  overrides.aircraft_file = o.common.aircraft_file;
  if (app.count("--integrator") > 0) overrides.integrator = o.integrator;
  if (app.count("--rtol") > 0) overrides.relative_tolerance = o.rtol;
  if (app.count("--height") > 0) overrides.noe_height_m = o.noe.height_m;
  if (app.count("--duration") > 0) overrides.noe_duration_s = o.noe.duration_s;
  Scenario scenario = experiments::load_scenario(o.scenario, overrides);
  if (scenario.initial_state != InitialStateKind::paper &&
      scenario.initial_state != InitialStateKind::exact_start) {
    throw ScenarioError(o.scenario.string(), "initial_state",
                        "fig6 runs from the paper's and from the exact start: must be \"paper\" "
                        "or \"exact_start\"");
  }
  if (o.common.smoke) scenario.duration_s = 2.0;
  return scenario;
}

struct Case {
  const char* name;
  State start;
  const char* controller;  // registered
};

// One case: its metrics (and the thrust and elevator it needed against the aircraft's limits),
// or the error that stopped it, reported as the result of that case.
json run_case(const Case& c, const Plant& plant, const Controller& controller,
              const SimulationOptions& simulation,
              std::vector<std::pair<std::string, CsvTable>>& tables) {
  json entry;
  try {
    const SimulationResult result = simulate_closed_loop(plant, controller, c.start, simulation);
    entry = to_json(tracking_metrics(result));
    entry["ode_statistics"] = to_json(result.statistics);
    if (plant.actuators().limits) {
      entry["actuators"] = to_json(actuator_report(result, *plant.actuators().limits));
    }
    tables.emplace_back(c.name, trajectory_table(result));
  } catch (const SimulationError& e) {
    entry = {{"error", e.what()}};
  }
  const State si = state_to_si(c.start, plant.model().g);
  entry["initial_state_SI"] = std::vector<double>(si.data(), si.data() + 6);
  return entry;
}

// The paper's case must run; every case that ran stayed below the divergence limit; every number
// is sane. Then the folder is replaced as a whole: a failed run leaves the old set as it was.
void check_and_write(ResultFolder& folder, const json& document,
                     const std::vector<std::pair<std::string, CsvTable>>& tables, double limit_m) {
  if (document["cases"]["paper_initial_state"].contains("error")) {
    throw SimulationError(document["cases"]["paper_initial_state"]["error"].get<std::string>());
  }
  for (const auto& [name, entry] : document["cases"].items()) {
    if (entry.contains("error")) continue;
    check_at_most(entry["max_total_error_m"].get<double>(), limit_m, "max total error of " + name,
                  "m", "the simulation's divergence limit");
  }
  check_numbers_sane(document, "metrics.json");
  for (const auto& [name, table] : tables) check_numbers_sane(table, name + ".csv");
  for (const auto& [name, table] : tables) table.write(folder.file(name + ".csv"));
  write_json(folder.file("metrics.json"), with_provenance(document));
  folder.commit();
}

void print_summary(const json& document, const FeedbackGains& gains,
                   const std::filesystem::path& out) {
  fmt::print("fig6: feedforward + feedback (eps1 {}, beta1 {}, beta2 {}), NOE, {} s\n", gains.eps1,
             gains.beta1, gains.beta2, document["duration_s"].get<double>());
  for (const char* name :
       {"paper_initial_state", "exact_initial_state", "feedback_only_same_gains"}) {
    const json& entry = document["cases"][name];
    if (entry.contains("error")) {
      fmt::print("  {:<26} {}\n", name, entry["error"].get<std::string>());
      continue;
    }
    fmt::print("  {:<26} max total error {:.4g} m (|e_x| {:.3g} m, |e_z| {:.3g} m)", name,
               entry["max_total_error_m"].get<double>(), entry["max_abs_ex_m"].get<double>(),
               entry["max_abs_ez_m"].get<double>());
    if (entry.contains("actuators")) {
      const json& a = entry["actuators"];
      fmt::print("; T/W {:.3g}-{:.3g}, elevator {:.3g} deg{}",
                 a["min_thrust_to_weight"].get<double>(), a["peak_thrust_to_weight"].get<double>(),
                 a["peak_elevator_deg"].get<double>(),
                 a["feasible"].get<bool>() ? "" : " (beyond the limits)");
    }
    fmt::print("\n");
  }
  fmt::print("  paper (Fig 6): 0.12 m from the printed initial state\n");
  fmt::print("  wrote {}\n", out.string());
}

void run_fig6(const CLI::App& app, const Fig6Options& o) {
  ResultFolder folder(o.common.out, "fig6");  // before the work: a bad --out fails at once
  Scenario scenario = fig6_scenario(app, o);
  // The controller's and the inversion's model: the printed slips, if any.
  scenario.design_slips = parse_slips(o.slips);
  const ScaledModel model = design_model(scenario);
  const Plant plant = flown_plant(scenario);  // the paper's: the design aircraft, ideal actuators
  const std::shared_ptr<const Command> command = scenario.command;
  const double speed = design_airspeed_mps(scenario);
  const NominalSystem nominal = nominal_system(model, speed);
  FeedbackGains gains = printed_gains_with_feedforward();
  if (o.gains_choice == "lqr") gains.k = lqr_k(nominal);

  const InternalDynamics dynamics(model, command, speed);
  BoundedSolution inversion = invert_picard(dynamics);
  experiments::check_inversion_health(inversion, inversion.history.back().residual_41);
  const auto feedforward = std::make_shared<const BoundedPitchReference>(std::move(inversion));
  SimulationOptions simulation = simulation_options(scenario);

  const State paper_start = paper_initial_state(speed, model.g);
  const State exact_start = exact_initial_state(paper_start, *feedforward);
  const PitchReferencePoint eta_s0 = feedforward->at(0.0);
  // The feedback-only case: the same gains on theta* = the level trim.
  const Case cases[] = {{"paper_initial_state", paper_start, "feedforward_feedback"},
                        {"exact_initial_state", exact_start, "feedforward_feedback"},
                        {"feedback_only_same_gains", paper_start, "feedback_only"}};
  json document;
  document["model"] = to_json(model);
  document["slips"] = to_json(model.slips);
  document["gains"] = to_json(gains);
  document["gains_source"] = o.gains_choice;
  document["command"] = command->describe();
  document["eta_s0"] = {eta_s0.theta, eta_s0.theta_dot};
  document["duration_s"] = simulation.duration_s;
  document["ode_relative_tolerance"] = simulation.ode.relative_tolerance;
  document["scenario"] = to_json(scenario);
  std::vector<std::pair<std::string, CsvTable>> tables;
  const DesignContext context = design_context(scenario, feedforward);
  for (const Case& c : cases) {
    const auto controller = registered_controller(c.controller, to_json(gains)).make(context);
    document["cases"][c.name] = run_case(c, plant, *controller, simulation, tables);
  }
  if (plant.actuators().limits) {
    document["actuator_limits"] = to_json(*plant.actuators().limits);
  }
  if (plant.gusts())
    tables.emplace_back("gusts", gust_table(*plant.gusts(), output_times(simulation)));
  check_and_write(folder, document, tables, simulation.max_tracking_error_m);
  print_summary(document, gains, o.common.out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fig 6 and 7: NOE manoeuvre with feedforward plus feedback control", "fig6"};
  Fig6Options options;
  add_options(app, options);
  return ctol::experiments::run_experiment(argc, argv, app, [&] { run_fig6(app, options); });
}
