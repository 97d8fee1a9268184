// falsify(): one falsification run (ctol::falsify) of a problem, given as a file or a dict, for a
// registered controller or a Python one, returned as its row (the rows.jsonl of the falsify
// program); list_falsifiers(): the registered falsifiers. The search runs on a thread of its own
// with the GIL released (run_interruptibly), a Python controller taking it for each call. Once
// an interrupt is kept, the controller's next design is refused: that simulation fails, which
// ends the search, and the interrupt is raised.
#include <cstdint>
#include <filesystem>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "bindings.hpp"
#include "ctol/falsification/falsification_campaign.hpp"

namespace ctol::python {
namespace {

// The problem: a path (a str or an os.PathLike) or a dict of a problem file's fields, named in
// errors by `file`, whose folder resolves the scenario path in it (default: the current one).
std::shared_ptr<const FalsificationProblem> problem_of(py::handle value, py::handle file) {
  const auto is_path = [](py::handle v) {
    return py::isinstance<py::str>(v) || py::hasattr(v, "__fspath__");
  };
  if (py::isinstance<py::dict>(value)) {
    if (!file.is_none() && !is_path(file)) throw py::type_error("falsify: file must be a path");
    const std::filesystem::path named =
        file.is_none() ? std::filesystem::path("problem") : file.cast<std::filesystem::path>();
    nlohmann::json document = json_of(value, "problem");
    return std::make_shared<const FalsificationProblem>(
        falsification_problem_from_json(document, named));
  }
  if (is_path(value)) {
    if (!file.is_none()) {
      throw InputError(
          "falsify: file names a problem given as a dict; a problem file is named "
          "by its path");
    }
    return std::make_shared<const FalsificationProblem>(
        read_falsification_problem(value.cast<std::filesystem::path>()));
  }
  throw py::type_error("falsify: problem must be a path or a dict, not " +
                       py::str(py::type::handle_of(value).attr("__name__")).cast<std::string>());
}

// A count in [low, 2^64): an int (a NumPy integer too, never a bool); TypeError for another
// type, InputError for a value out of range.
std::uint64_t count_of(py::handle value, const char* what, std::uint64_t low) {
  const std::string type = py::str(py::type::handle_of(value).attr("__name__"));
  if (PyBool_Check(value.ptr()) || !PyIndex_Check(value.ptr())) {
    throw py::type_error(fmt::format("falsify: {} must be an int, not {}", what, type));
  }
  const py::object number = py::reinterpret_steal<py::object>(PyNumber_Index(value.ptr()));
  if (!number) throw py::error_already_set();
  const unsigned long long count = PyLong_AsUnsignedLongLong(number.ptr());
  const bool outside = count == static_cast<unsigned long long>(-1) && PyErr_Occurred();
  if (outside) PyErr_Clear();
  if (outside || count < low) {
    throw InputError(fmt::format("falsify: {} must be in [{}, 2^64), not {}", what, low,
                                 py::repr(number).cast<std::string>()));
  }
  return count;
}

// The controller: the registered `method` (default feedforward_feedback) with `parameters`, or
// the Python `controller` as run() takes it, not both.
RunController controller_of(const std::optional<std::string>& method, py::object parameters,
                            py::object controller) {
  if (controller.is_none()) {
    const nlohmann::json p =
        parameters.is_none() ? nlohmann::json::object() : json_of(parameters, "parameters");
    return registered_controller(method.value_or("feedforward_feedback"), p);
  }
  if (method) throw InputError("falsify: method and controller given; search one of them");
  if (!parameters.is_none()) {
    throw InputError("parameters are a registered method's; a Python controller has its own");
  }
  const std::string name = controller_name(controller);
  return {name, controller_factory(std::move(controller))};
}

// The controller whose design is refused once an interrupt is kept, ending the search.
RunController stopping_at_interrupt(RunController controller) {
  const ControllerFactory make = std::move(controller.make);
  controller.make = [make](const DesignContext& context) {
    if (interrupt_pending()) throw Error("an interrupt is being raised: the search stops");
    return make(context);
  };
  return controller;
}

py::object falsify_problem(const py::object& problem_value, const py::object& file,
                           const std::optional<std::string>& method, py::object parameters,
                           py::object controller, const std::string& falsifier,
                           const py::object& budget_value, const py::object& seed_value) {
  const std::uint64_t budget = count_of(budget_value, "budget", 1);
  const std::uint64_t seed = count_of(seed_value, "seed", 0);
  if (budget > std::numeric_limits<std::size_t>::max()) {
    throw InputError("falsify: budget is larger than this platform counts");
  }
  const FalsifierType& type = FalsifierRegistry::instance().find(falsifier);
  const std::shared_ptr<const FalsificationProblem> problem = problem_of(problem_value, file);
  const RunController flown =
      stopping_at_interrupt(controller_of(method, std::move(parameters), std::move(controller)));
  std::optional<FalsificationRun> run;
  run_interruptibly([&] {
    const FalsificationObjective objective(problem, flown);
    run = ctol::falsify(objective, type.name, static_cast<std::size_t>(budget), seed);
  });
  return to_python(to_json(*run, *problem));
}

// Every registered falsifier: {name, summary, parameters: {name: its description}, defaults}.
py::list falsifier_list() {
  py::list list;
  for (const FalsifierType* f : FalsifierRegistry::instance().entries()) {
    py::dict entry, parameters;
    entry["name"] = f->name;
    entry["summary"] = f->summary;
    for (const ParameterSpec& p : f->parameters) parameters[py::str(p.name)] = describe(p);
    entry["parameters"] = parameters;
    entry["defaults"] = to_python(checked_parameters(nlohmann::json::object(), f->parameters, ""));
    list.append(entry);
  }
  return list;
}

}  // namespace

void bind_falsify(py::module_& m) {
  m.def("falsify", &falsify_problem, py::arg("problem"), py::kw_only(),
        py::arg("file") = py::none(), py::arg("method") = py::none(),
        py::arg("parameters") = py::none(), py::arg("controller") = py::none(),
        py::arg("falsifier") = "random", py::arg("budget") = 300, py::arg("seed") = 0,
        "Searches a falsification problem (a path, or a dict of a problem file's fields named by "
        "`file`, whose folder resolves its scenario path) for an input that violates its "
        "requirement: the registered `falsifier` with `budget` simulations from `seed`, flying "
        "the registered `method` (default feedforward_feedback) with `parameters` or "
        "`controller` (as run() takes it), not both. Returns the run's row as a dict. Raises "
        "for a bad problem, controller, falsifier, budget or seed; an interrupt (Ctrl-C, or "
        "KeyboardInterrupt or SystemExit raised in the controller) ends the search and is "
        "raised.");
  m.def("list_falsifiers", &falsifier_list,
        "Every registered falsifier: {name, summary, parameters, defaults}.");
}

}  // namespace ctol::python
