// What the units of the Python module `ctol` share: the conversions between JSON and Python
// objects, NumPy arrays of the core's vectors, the handles that give Python the core's shared,
// immutable objects, and one bind_* function per unit (module.cpp calls them in order).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>
#include <nlohmann/json.hpp>

#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/scoreboard/scoreboard.hpp"

namespace ctol::python {

namespace py = pybind11;

// JSON <-> Python: null, bools, integers, floats, strings, lists and dicts (NumPy scalars and
// arrays are taken as numbers and lists). A value JSON cannot hold raises InputError.
py::object to_python(const nlohmann::json& value);
nlohmann::json json_of(py::handle value, const std::string& what = "value");

py::array_t<double> array_of(const std::vector<double>& values);
py::array_t<double> array_of(const double* values, py::ssize_t size);
// A copy as a C-contiguous array of doubles, with its shape; TypeError for what is not numeric.
py::array_t<double, py::array::c_style | py::array::forcecast> doubles_of(py::handle value);

// Python holds the core's shared, immutable objects through these (pybind11 holds no
// shared_ptr<const T>).
struct CommandHandle {
  std::shared_ptr<const Command> command;
};
struct InversionHandle {
  std::shared_ptr<const BoundedPitchReference> reference;
};

// The controller factory of a Python object: an instance of ctol.Controller (flown as it is) or a
// callable that returns one for each run (the class itself, or a function of the design context).
ControllerFactory controller_factory(py::object controller);
// The name the rows give it.
std::string controller_name(py::handle controller);

// The Python class of a core exception ("TransformError", ...), made by bind_errors.
py::handle error_class(const std::string& name);

void bind_errors(py::module_& m);
void bind_model(py::module_& m);
void bind_inversion(py::module_& m);
void bind_scenarios(py::module_& m);
void bind_controllers(py::module_& m);
void bind_runs(py::module_& m);

}  // namespace ctol::python
