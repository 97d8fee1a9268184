// The core's exceptions as Python exceptions of the same names and hierarchy (ctol.Error is a
// RuntimeError; ctol.ParameterError and ctol.ScenarioError are ctol.InputErrors), with the same
// one-line message and the data they carry as attributes. Every other ctol::Error is a
// ctol.Error (an InputError of another class a ctol.InputError), and an exception of the JSON
// library that reaches the module (a value a reader could not take) a ctol.InputError.
#include <exception>
#include <map>
#include <utility>

#include "bindings.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/scenario/scenario.hpp"

namespace ctol::python {
namespace {

// The classes live as long as the interpreter: a reference is held here and never dropped (the
// process ends before they would be).
std::map<std::string, PyObject*>& classes() {
  static std::map<std::string, PyObject*> made;
  return made;
}

void make_class(py::module_& m, const std::string& name, PyObject* base, const char* doc) {
  const std::string qualified = "ctol." + name;
  PyObject* type = PyErr_NewExceptionWithDoc(qualified.c_str(), doc, base, nullptr);
  if (!type) throw py::error_already_set();
  classes()[name] = type;
  m.attr(name.c_str()) = py::handle(type);
}

using Attributes = std::vector<std::pair<const char*, py::object>>;

void raise(const std::string& name, const char* message, const Attributes& attributes = {}) {
  const py::handle type = error_class(name);
  py::object instance = type(py::str(message));
  for (const auto& [key, value] : attributes) instance.attr(key) = value;
  PyErr_SetObject(type.ptr(), instance.ptr());
}

py::object optional_number(const std::optional<double>& value) {
  return value ? py::object(py::float_(*value)) : py::object(py::none());
}

void translate(std::exception_ptr error) {
  try {
    std::rethrow_exception(error);
  } catch (const ScenarioError& e) {
    raise("ScenarioError", e.what(),
          {{"file", py::str(e.file())},
           {"path", py::str(e.path())},
           {"reason", py::str(e.reason())}});
  } catch (const ParameterError& e) {
    raise("ParameterError", e.what(),
          {{"path", py::str(e.path())}, {"reason", py::str(e.reason())}});
  } catch (const InputError& e) {
    raise("InputError", e.what());
  } catch (const DesignError& e) {
    raise("DesignError", e.what());
  } catch (const TransformError& e) {
    raise("TransformError", e.what());
  } catch (const SimulationError& e) {
    raise("SimulationError", e.what(),
          {{"kind", py::str(to_string(e.kind()))}, {"time_s", optional_number(e.time_s())}});
  } catch (const InversionError& e) {
    raise("InversionError", e.what(),
          {{"reason", py::str(to_string(e.reason()))}, {"updates_rad", py::cast(e.updates_rad())}});
  } catch (const HealthCheckError& e) {
    raise("HealthCheckError", e.what(),
          {{"check", py::str(e.check())}, {"value", py::float_(e.value())}});
  } catch (const Error& e) {
    raise("Error", e.what());
  } catch (const nlohmann::json::exception& e) {  // a JSON value the core's reader refused
    raise("InputError", e.what());
  }
}

}  // namespace

py::handle error_class(const std::string& name) {
  return py::handle(classes().at(name));
}

void bind_errors(py::module_& m) {
  make_class(m, "Error", PyExc_RuntimeError, "Base of every error the suite raises on purpose.");
  PyObject* base = classes()["Error"];
  make_class(m, "InputError", base,
             "Bad input: an aircraft or scenario file or dict, a parameter, a name.");
  make_class(m, "ParameterError", classes()["InputError"],
             "A value refused at a JSON path: attributes path and reason.");
  make_class(m, "ScenarioError", classes()["InputError"],
             "A scenario refused: attributes file, path (its JSON path) and reason.");
  make_class(m, "DesignError", base, "A controller design that cannot be done (CARE, ...).");
  make_class(m, "TransformError", base,
             "The control transform has no physical solution at this state and demand.");
  make_class(m, "SimulationError", base,
             "A run that failed: attributes kind (integrator, diverged, transform_infeasible) and "
             "time_s.");
  make_class(m, "InversionError", base,
             "The stable inversion found no bounded solution: attributes reason and updates_rad.");
  make_class(m, "HealthCheckError", base,
             "A result that is numerically meaningless: attributes check and value.");
  py::register_exception_translator(&translate);
}

}  // namespace ctol::python
