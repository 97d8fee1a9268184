// What the units of the Python module `ctol` share: the conversions between JSON and Python
// objects, NumPy arrays of the core's vectors, the handles that give Python the core's shared,
// immutable objects, and one bind_* function per unit (module.cpp calls them in order).
#pragma once

#include <functional>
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
// arrays are taken as numbers and lists). A value JSON cannot hold raises InputError naming its
// path from `what` ("parameters.gains[2]"): NaN and infinities, an integer outside [-2^63, 2^64),
// a str with a lone surrogate, a key that is no str, a dict or list that contains itself, nesting
// deeper than kMaxJsonDepth (the limit of the suite's JSON files), any other type.
py::object to_python(const nlohmann::json& value);
nlohmann::json json_of(py::handle value, const std::string& what = "value");
// A str as UTF-8; InputError naming `what` for one that has none (a lone surrogate). `kind`
// names it in the message ("str", "key").
std::string utf8_of(py::handle text, const std::string& what, const char* kind = "str");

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

// Interrupts (interrupt.cpp). A Python exception that is no Exception (KeyboardInterrupt,
// SystemExit) is an interrupt: keep_interrupt keeps it (with the GIL) for the call that started
// the core to raise, and returns false, keeping nothing, when no such call runs;
// interrupt_pending() says one is kept and not yet raised (no GIL needed).
bool is_interrupt(const py::error_already_set& e);
bool keep_interrupt(const py::error_already_set& e);
bool interrupt_pending();
// How many interrupts were kept so far in the process: one kept after a call began stops it.
unsigned long interrupts_so_far();
// Runs `work` (which must not touch Python without taking the GIL) on a thread of its own while
// the calling thread, the GIL released, checks for signals every 20 ms (PyErr_CheckSignals, which
// acts in the main thread): a signal handler's exception (KeyboardInterrupt) is kept. When `work`
// has ended, an interrupt kept meanwhile is raised, else what `work` threw is rethrown.
void run_interruptibly(const std::function<void()>& work);

// The Python class of a core exception ("TransformError", ...), made by bind_errors.
py::handle error_class(const std::string& name);

void bind_errors(py::module_& m);
void bind_model(py::module_& m);
void bind_inversion(py::module_& m);
void bind_scenarios(py::module_& m);
void bind_controllers(py::module_& m);
void bind_runs(py::module_& m);
void bind_falsify(py::module_& m);

}  // namespace ctol::python
