// Scenarios (read from a file or built from a dict, with the same strict checks and messages)
// and the registries of controllers, commands and integrators.
#include <filesystem>

#include "bindings.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/reference/command_registry.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/simulation/integrator_registry.hpp"

namespace ctol::python {
namespace {

// Every entry: {name, summary, parameters: {name: its description}, defaults: {name: value}}.
template <class Entry>
py::list registry_list(const Registry<Entry>& registry) {
  py::list list;
  for (const Entry* e : registry.entries()) {
    py::dict entry, parameters;
    entry["name"] = e->name;
    entry["summary"] = e->summary;
    for (const ParameterSpec& p : e->parameters) parameters[py::str(p.name)] = describe(p);
    entry["parameters"] = parameters;
    try {
      entry["defaults"] =
          to_python(checked_parameters(nlohmann::json::object(), e->parameters, ""));
    } catch (const ParameterError&) {  // a required parameter: no defaults for all
      entry["defaults"] = py::none();
    }
    list.append(entry);
  }
  return list;
}

Scenario from_dict(py::handle document, const std::filesystem::path& file) {
  return scenario_from_json(json_of(document, "scenario"), file);
}

void bind_scenario_class(py::module_& m) {
  py::class_<Scenario>(m, "Scenario",
                       "Everything one run needs: aircraft, actuators, initial state, command, "
                       "duration, integrator and the specification it is judged by.")
      .def_readonly("name", &Scenario::name)
      .def_property_readonly("file", [](const Scenario& s) { return s.file.string(); })
      .def_readonly("description", &Scenario::description)
      .def_readonly("duration_s", &Scenario::duration_s)
      .def_readonly("integrator", &Scenario::integrator)
      .def_readonly("command_type", &Scenario::command_type)
      .def_readonly("design_aircraft", &Scenario::design_aircraft)
      .def_readonly("flown_aircraft", &Scenario::flown_aircraft)
      .def_property_readonly("initial_state_kind",
                             [](const Scenario& s) { return to_string(s.initial_state); })
      .def_property_readonly("command", [](const Scenario& s) { return CommandHandle{s.command}; })
      .def_property_readonly("design_model", [](const Scenario& s) { return design_model(s); })
      .def_property_readonly("design_airspeed_mps",
                             [](const Scenario& s) { return design_airspeed_mps(s); })
      .def_property_readonly("spec", [](const Scenario& s) { return to_python(*s.spec); })
      .def(
          "initial_state",
          [](const Scenario& s) {
            const State x0 = initial_state(s);
            return array_of(x0.data(), 6);
          },
          "The plant's initial state, scaled (an exact start computes the inversion).")
      .def(
          "to_dict", [](const Scenario& s) { return to_python(to_json(s)); },
          "The scenario as resolved: every default filled in.")
      .def("__repr__", [](const Scenario& s) { return "<ctol.Scenario '" + s.name + "'>"; });
}

}  // namespace

void bind_scenarios(py::module_& m) {
  bind_scenario_class(m);
  m.def(
      "load_scenario", [](const std::filesystem::path& path) { return read_scenario_file(path); },
      py::arg("path"), "Reads and checks a scenario file (ScenarioError naming the JSON path).");
  m.def(
      "load_scenario_dict",
      [](const std::filesystem::path& path) { return to_python(read_scenario_document(path)); },
      py::arg("path"),
      "A scenario file parsed strictly (a key given twice refused) but not checked: a dict to "
      "change and pass to scenario_from_dict.");
  m.def("scenario_from_dict", &from_dict, py::arg("document"), py::arg("file") = "scenario",
        "A scenario from a dict of a scenario file's fields, checked as a file is. `file` names it "
        "in errors, its stem is the scenario's name and its folder resolves relative paths.");
  m.def(
      "list_methods", [] { return registry_list(ControllerRegistry::instance()); },
      "Every registered controller: {name, summary, parameters, defaults}.");
  m.def(
      "list_commands", [] { return registry_list(CommandRegistry::instance()); },
      "Every registered command type: {name, summary, parameters, defaults}.");
  m.def(
      "list_integrators", [] { return registry_list(IntegratorRegistry::instance()); },
      "Every registered integrator: {name, summary, parameters, defaults}.");
  m.def(
      "stable_inversion",
      [](const Scenario& s, const InversionOptions& o) {
        py::gil_scoped_release release;
        return InversionHandle{
            feedforward_reference(design_model(s), s.command, design_airspeed_mps(s), o)};
      },
      py::arg("scenario"), py::arg("options") = InversionOptions{},
      "The stable inversion on a scenario's design model, command and design speed: its "
      "feedforward theta*(t).");
}

}  // namespace ctol::python
