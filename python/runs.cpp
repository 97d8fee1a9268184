// run(): one scenario flown by a registered method or a Python controller, through the
// scoreboard's own cell (ctol::run_scenario), with the trajectory as NumPy arrays; scoreboard():
// the rows of the fixed schema. Both release the GIL while the core runs, on a thread of its own
// while the calling one watches for Ctrl-C (run_interruptibly).
#include <exception>
#include <optional>

#include "bindings.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol::python {
namespace {

// What run() returns: the row, the metrics of the trajectory, the trajectory's columns.
struct RunResult {
  ScenarioRun run;
  nlohmann::json metrics;  // null when the run never started
  py::dict trajectory;
};

Scenario scenario_of(py::handle value) {
  if (py::isinstance<Scenario>(value)) return value.cast<Scenario>();
  if (py::isinstance<py::dict>(value))
    return scenario_from_json(json_of(value, "scenario"), "scenario");
  if (py::isinstance<py::str>(value) || py::hasattr(value, "__fspath__")) {
    return read_scenario_file(py::str(value).cast<std::string>());
  }
  throw py::type_error("scenario must be a ctol.Scenario, a path or a dict");
}

// The metrics of a fig6 case: tracking, the integrator's counts, the actuators against the
// plant's limits when it has them.
nlohmann::json metrics_of(const SimulationResult& result, const Plant& plant) {
  nlohmann::json metrics = to_json(tracking_metrics(result));
  metrics["ode_statistics"] = to_json(result.statistics);
  if (plant.actuators().limits) {
    metrics["actuators"] = to_json(actuator_report(result, *plant.actuators().limits));
  }
  return metrics;
}

// The trajectory's columns (those of the trajectory CSV, SI, units in the names) as arrays.
py::dict columns_of(const SimulationResult& result) {
  const CsvTable table = trajectory_table(result);
  py::dict columns;
  const auto n = static_cast<py::ssize_t>(table.rows());
  for (std::size_t k = 0; k < table.columns().size(); ++k) {
    py::array_t<double> column(n);
    double* out = column.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) out[i] = table.data()[static_cast<std::size_t>(i)][k];
    columns[py::str(table.columns()[k])] = column;
  }
  return columns;
}

RunResult result_of(ScenarioRun run, const Scenario& scenario) {
  RunResult r{std::move(run), nullptr, py::dict()};
  if (r.run.result) {
    r.metrics = metrics_of(*r.run.result, flown_plant(scenario));
    r.trajectory = columns_of(*r.run.result);
  }
  return r;
}

RunResult run(py::handle scenario_value, const std::optional<std::string>& method,
              py::object parameters, py::object controller) {
  const Scenario scenario = scenario_of(scenario_value);
  std::optional<ScenarioRun> flown;
  if (!controller.is_none()) {
    if (method) throw InputError("run: method and controller given; fly one of them");
    if (!parameters.is_none()) {
      throw InputError("parameters are a registered method's; a Python controller has its own");
    }
    const ControllerFactory make = controller_factory(controller);
    const std::string name = controller_name(controller);
    run_interruptibly([&] { flown = run_scenario(scenario, RunController{name, make}); });
  } else {
    const nlohmann::json p =
        parameters.is_none() ? nlohmann::json::object() : json_of(parameters, "parameters");
    const std::string registered = method.value_or("feedforward_feedback");
    run_interruptibly([&] { flown = run_scenario(scenario, registered, p); });
  }
  return result_of(std::move(*flown), scenario);
}

// A board stops, after the cells in flight, once an interrupt is kept.
struct BoardInterrupted : std::exception {
  const char* what() const noexcept override { return "the scoreboard was interrupted"; }
};

py::list scoreboard(const std::vector<std::string>& scenarios,
                    const std::vector<std::string>& methods, const std::filesystem::path& folder,
                    unsigned threads) {
  const unsigned long interrupts = interrupts_so_far();
  ScoreboardOptions options{
      .scenario_folder = folder,
      .scenarios = scenarios,
      .methods = methods,
      .threads = threads,
      .progress = [interrupts](std::size_t, std::size_t, const ScoreboardRow&) {
        if (interrupts_so_far() != interrupts) throw BoardInterrupted();
      }};
  Scoreboard board;
  run_interruptibly([&] { board = run_scoreboard(options); });
  py::list rows;
  for (const ScoreboardRow& row : board.rows) rows.append(to_python(to_json(row)));
  return rows;
}

py::list margins_of(const ScoreboardRow& row) {
  py::list list;
  for (const LimitMargin& m : row.margins) list.append(to_python(to_json(m)));
  return list;
}

}  // namespace

void bind_runs(py::module_& m) {
  py::class_<RunResult>(m, "Result", "One run: its verdict, margins, metrics and trajectory.")
      .def_property_readonly(
          "verdict", [](const RunResult& r) { return to_string(r.run.row.verdict); },
          "pass, fail, diverged, inversion_failed, transform_infeasible or "
          "controller_error.")
      .def_property_readonly("message", [](const RunResult& r) { return r.run.row.message; })
      .def_property_readonly(
          "margins", [](const RunResult& r) { return margins_of(r.run.row); },
          "One dict per bound of the specification (margin < 0: violated).")
      .def_property_readonly(
          "row", [](const RunResult& r) { return to_python(to_json(r.run.row)); },
          "The scoreboard's row of this run (docs/scoreboard.md).")
      .def_property_readonly(
          "metrics", [](const RunResult& r) { return to_python(r.metrics); },
          "Tracking metrics, integrator counts and actuator report (None when "
          "the run never started).")
      .def_readonly("trajectory", &RunResult::trajectory,
                    "The trajectory CSV's columns as arrays (SI, units in the names).")
      .def_property_readonly("inversion_cpu_time_s",
                             [](const RunResult& r) { return r.run.inversion_cpu_time_s; })
      .def("__repr__", [](const RunResult& r) {
        return "<ctol.Result " + r.run.row.scenario + " x " + r.run.row.method + ": " +
               to_string(r.run.row.verdict) + ">";
      });
  m.def("run", &run, py::arg("scenario"), py::kw_only(), py::arg("method") = py::none(),
        py::arg("parameters") = py::none(), py::arg("controller") = py::none(),
        "Flies a scenario (a ctol.Scenario, a path or a dict) as a scoreboard cell does: the "
        "registered `method` (default feedforward_feedback) with `parameters`, or `controller` (a "
        "ctol.Controller, or a class or function returning one), not both. Raises for a bad "
        "scenario, method or parameter; the run's own failure is its verdict. An interrupt "
        "(Ctrl-C, or KeyboardInterrupt or SystemExit raised in the controller) ends the run and "
        "is raised.");
  m.def("_scoreboard", &scoreboard, py::arg("scenarios"), py::arg("methods"), py::arg("folder"),
        py::arg("threads"));
}

}  // namespace ctol::python
