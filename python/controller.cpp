// A controller written in Python: subclass ctol.Controller, define output(t, plant), and fly it
// with run(scenario, controller=obj) or register its class by name for the scoreboard. The
// Python object is a pybind11 trampoline of a ctol::StaticController: the simulation calls it as
// any controller, and each call takes the GIL (the run itself releases it). A Python exception
// in it ends the run as controller_error with the exception's message (ctol.TransformError as
// transform_infeasible, as from any controller); KeyboardInterrupt and SystemExit are
// interrupts (interrupt.cpp), raised by the call that started the run.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "bindings.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/input_text.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/dynamics.hpp"

namespace ctol::python {
namespace {

// The error of a Python controller: its class is controller_error (not a core error).
class PythonControllerError : public Error {
 public:
  using Error::Error;
};

// The base bound as ctol.Controller: what the run gives it (the command, the design model).
class PythonController : public StaticController {
 public:
  // Before each run: keeps the context's command and design model, then calls design(context).
  void prepare(const DesignContext& context) {
    command_ = context.command;
    model_ = context.design_model;
    design(context);
  }
  virtual void design(const DesignContext&) {}
  std::string name() const override { return "python_controller"; }
  nlohmann::json parameters() const override { return nlohmann::json::object(); }
  const Command& command() const override {
    if (!command_) throw InputError("a Python controller flies only in run() or the scoreboard");
    return *command_;
  }

 protected:
  // The demand its controls give on the design model: for a controller without an outer loop.
  Demand demand_of(const Measurement& plant, const Controls& controls) const {
    const State rate = state_derivative(model_, plant.state, plant.path, controls);
    return {rate(state_index::x_dot), rate(state_index::z_dot)};
  }

 private:
  std::shared_ptr<const Command> command_;
  ScaledModel model_{};
};

// "ValueError: the message", one line.
std::string one_line(const py::error_already_set& e) {
  std::string text = py::str(e.type().attr("__name__")).cast<std::string>() + ": " +
                     py::str(e.value()).cast<std::string>();
  for (char& c : text) {
    if (c == '\n') c = ' ';
  }
  return text;
}

// A Python exception as the C++ exception that gives its class to the run. An interrupt
// (KeyboardInterrupt, SystemExit) raised in a run is kept for the caller to raise and ends the
// run; raised outside one, it goes on as it is.
[[noreturn]] void rethrow_in_cpp(const py::error_already_set& e, const char* where, double t) {
  if (is_interrupt(e)) {
    if (!keep_interrupt(e)) throw e;
    throw PythonControllerError(
        fmt::format("{} (in {} at t = {} s): the run stops", one_line(e), where, t));
  }
  if (e.matches(error_class("TransformError"))) {
    throw TransformError(py::str(e.value()).cast<std::string>());
  }
  throw PythonControllerError(fmt::format("{} (in {} at t = {} s)", one_line(e), where, t));
}

// Once an interrupt is kept, a Python controller's calls end their runs at once.
void check_no_interrupt(const char* where, double t) {
  if (interrupt_pending()) {
    throw PythonControllerError(
        fmt::format("an interrupt is being raised (in {} at t = {} s): the run stops", where, t));
  }
}

// What a returned value is, for a message: "ndarray of shape (2, 1)", "tuple of 3 items", "str".
std::string described(py::handle value) {
  const std::string type = py::str(py::type::handle_of(value).attr("__name__"));
  if (py::hasattr(value, "shape")) {
    return type + " of shape " + py::str(py::tuple(value.attr("shape"))).cast<std::string>();
  }
  if (py::isinstance<py::tuple>(value) || py::isinstance<py::list>(value)) {
    return fmt::format("{} of {} items", type, py::len(value));
  }
  return type;
}

// One number of a control pair: a float, an int or a NumPy scalar (not an array of one).
bool is_number(py::handle item) {
  if (PyFloat_Check(item.ptr()) || PyLong_Check(item.ptr())) return true;
  return PyNumber_Check(item.ptr()) && !PySequence_Check(item.ptr()) &&
         (!py::hasattr(item, "ndim") || item.attr("ndim").cast<long>() == 0);
}

// (u_x, u_m) of what output() returned: exactly two numbers, else the run's error naming what
// it was.
Controls controls_of(const py::object& result, double t) {
  const auto refuse = [&](const std::string& what) {
    return PythonControllerError(
        fmt::format("output(t, plant) must return (u_x, u_m), two numbers, or a "
                    "ctol.ControllerOutput, not a {} (at t = {} s)",
                    what, t));
  };
  const bool sequence = PySequence_Check(result.ptr()) && !PyUnicode_Check(result.ptr());
  if (!sequence || PySequence_Size(result.ptr()) != 2) throw refuse(described(result));
  double u[2];
  for (Py_ssize_t i = 0; i < 2; ++i) {
    const py::object item = py::reinterpret_steal<py::object>(PySequence_GetItem(result.ptr(), i));
    if (!item) throw py::error_already_set();
    if (!is_number(item)) {
      const bool array = py::hasattr(result, "shape");  // its shape says it all
      throw refuse(described(result) + (array ? "" : " holding a " + described(item)));
    }
    u[i] = PyFloat_AsDouble(item.ptr());
    if (u[i] == -1.0 && PyErr_Occurred()) throw py::error_already_set();
  }
  return {u[0], u[1]};
}

class PythonControllerTrampoline final : public PythonController {
 public:
  // Python's output(t, plant) reads the command from self.command, as it always could.
  ControllerOutput output(double t, const Measurement& plant, const CommandPoint&) const override {
    check_no_interrupt("output", t);
    const py::gil_scoped_acquire gil;
    const py::function method =
        py::get_override(static_cast<const PythonController*>(this), "output");
    if (!method) throw PythonControllerError("a ctol.Controller must define output(t, plant)");
    try {
      const py::object result = method(t, plant);
      if (py::isinstance<ControllerOutput>(result)) return result.cast<ControllerOutput>();
      const Controls controls = controls_of(result, t);
      return {controls, demand_of(plant, controls)};
    } catch (const py::error_already_set& e) {
      rethrow_in_cpp(e, "output", t);
    }
  }
  void design(const DesignContext& context) override {
    check_no_interrupt("design", 0.0);
    const py::gil_scoped_acquire gil;
    const py::function method =
        py::get_override(static_cast<const PythonController*>(this), "design");
    if (!method) return;
    try {
      method(context);
    } catch (const py::error_already_set& e) {
      rethrow_in_cpp(e, "design", 0.0);
    }
  }
  std::string name() const override {
    const py::gil_scoped_acquire gil;
    const py::function method =
        py::get_override(static_cast<const PythonController*>(this), "name");
    if (method) {
      const py::object name = method();
      if (!PyUnicode_Check(name.ptr())) {
        throw py::type_error(
            "controller: name() must return a str, not " +
            py::str(py::type::handle_of(name).attr("__name__")).cast<std::string>());
      }
      return utf8_of(name, "controller: name()");
    }
    return py::str(
               py::type::of(py::cast(static_cast<const PythonController*>(this))).attr("__name__"))
        .cast<std::string>();
  }
  nlohmann::json parameters() const override {
    const py::gil_scoped_acquire gil;
    const py::function method =
        py::get_override(static_cast<const PythonController*>(this), "parameters");
    return method ? json_of(method(), "parameters()") : nlohmann::json::object();
  }
};

// What the run flies: the Python object, kept alive for the run, released with the GIL.
class FlownPythonController final : public Controller {
 public:
  FlownPythonController(py::object owner, PythonController* controller)
      : owner_(std::move(owner)), controller_(controller) {}
  ~FlownPythonController() override {
    const py::gil_scoped_acquire gil;
    owner_ = py::object();
  }
  std::string name() const override { return controller_->name(); }
  nlohmann::json parameters() const override { return controller_->parameters(); }
  const Command& command() const override { return controller_->command(); }
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double> own,
                            std::span<double> own_rate) const override {
    return controller_->evaluate(t, plant, command, own, own_rate);
  }

 private:
  py::object owner_;
  PythonController* controller_;
};

std::unique_ptr<Controller> fly(py::object instance, const DesignContext& context) {
  auto* controller = instance.cast<PythonController*>();
  controller->prepare(context);
  return std::make_unique<FlownPythonController>(std::move(instance), controller);
}

// A fresh instance from the factory for every run.
std::unique_ptr<Controller> fly_new(const py::object& factory, const DesignContext& context) {
  check_no_interrupt("the controller's factory", 0.0);
  const py::gil_scoped_acquire gil;
  py::object instance;
  try {
    instance = factory();
  } catch (const py::error_already_set& e) {
    rethrow_in_cpp(e, "the controller's factory", 0.0);
  }
  if (!py::isinstance<PythonController>(instance)) {
    throw PythonControllerError("the controller's factory must return a ctol.Controller");
  }
  return fly(std::move(instance), context);
}

void register_controller(const std::string& name, py::object factory, const std::string& summary) {
  if (const std::string problem = registered_name_problem(name); !problem.empty()) {
    throw InputError("register_controller: " + problem);
  }
  if (!PyCallable_Check(factory.ptr()) || py::isinstance<PythonController>(factory)) {
    throw py::type_error(
        "register_controller needs a ctol.Controller subclass or a function returning one");
  }
  if (PyType_Check(factory.ptr()) &&
      PyObject_IsSubclass(factory.ptr(), py::type::of<PythonController>().ptr()) != 1) {
    throw py::type_error("register_controller: factory " +
                         py::str(factory.attr("__name__")).cast<std::string>() +
                         " is a class that is not a ctol.Controller subclass");
  }
  if (ControllerRegistry::instance().contains(name)) {
    throw InputError("controller " + quoted_excerpt(name) + " is registered already");
  }
  // The registry lives until the process ends, after the interpreter: its factory keeps the
  // Python object by a reference that is never dropped.
  const auto* held = new py::object(std::move(factory));
  ControllerRegistry::instance().add(
      {.name = name,
       .summary = summary,
       .parameters = {},
       .make = [held](const DesignContext& c, const nlohmann::json&) { return fly_new(*held, c); },
       .rank = 1000});
}

void bind_design_context(py::module_& m) {
  py::class_<DesignContext>(m, "DesignContext", "What a controller is designed with.")
      .def_readonly("model", &DesignContext::design_model, "The design model (scaled).")
      .def_property_readonly("command",
                             [](const DesignContext& c) { return CommandHandle{c.command}; })
      .def_readonly("airspeed_mps", &DesignContext::airspeed_mps)
      .def_property_readonly(
          "feedforward",
          [](const DesignContext& c) -> py::object {
            if (!c.feedforward) return py::none();
            return py::cast(InversionHandle{c.feedforward});
          },
          "The stable inversion's theta* along the command (ctol.Inversion), or None.")
      .def_property_readonly(
          "limits",
          [](const DesignContext& c) -> py::object {
            return c.limits ? to_python(to_json(*c.limits)) : py::object(py::none());
          },
          "The plant's actuator limits when the scenario limits them, else None.");
}

void bind_measurement(py::module_& m) {
  py::class_<Measurement>(m, "Measurement", "The plant's state (scaled) and its flight path.")
      .def_property_readonly(
          "state", [](const Measurement& p) { return array_of(p.state.data(), 6); },
          "(x, x', z, z', theta, theta'), x = X/g, z = Z/g.")
      .def_property_readonly("x", [](const Measurement& p) { return p.state(0); })
      .def_property_readonly("x_dot", [](const Measurement& p) { return p.state(1); })
      .def_property_readonly("z", [](const Measurement& p) { return p.state(2); })
      .def_property_readonly("z_dot", [](const Measurement& p) { return p.state(3); })
      .def_property_readonly("theta", [](const Measurement& p) { return p.state(4); })
      .def_property_readonly("theta_dot", [](const Measurement& p) { return p.state(5); })
      .def_property_readonly("v", [](const Measurement& p) { return p.path.v; })
      .def_property_readonly("gamma", [](const Measurement& p) { return p.path.gamma; })
      .def_property_readonly("alpha", [](const Measurement& p) { return p.path.alpha; });
  py::class_<ControllerOutput>(m, "ControllerOutput",
                               "Controls (u_x, u_m) and the demand (v_x, v_z) in g behind them.")
      .def(py::init([](double u_x, double u_m, double v_x, double v_z) {
             return ControllerOutput{{u_x, u_m}, {v_x, v_z}};
           }),
           py::arg("u_x"), py::arg("u_m"), py::arg("v_x"), py::arg("v_z"));
}

}  // namespace

ControllerFactory controller_factory(py::object controller) {
  if (!py::isinstance<PythonController>(controller) && !PyCallable_Check(controller.ptr())) {
    throw py::type_error("controller must be a ctol.Controller or a function returning one");
  }
  // The core copies and drops the factory without the GIL: the object's reference is counted
  // by a shared_ptr, and dropped with the GIL.
  const std::shared_ptr<py::object> held(new py::object(std::move(controller)), [](py::object* o) {
    const py::gil_scoped_acquire gil;
    delete o;
  });
  if (py::isinstance<PythonController>(*held)) {
    return [held](const DesignContext& c) {
      const py::gil_scoped_acquire gil;
      return fly(*held, c);
    };
  }
  return [held](const DesignContext& c) { return fly_new(*held, c); };
}

std::string controller_name(py::handle controller) {
  if (py::isinstance<PythonController>(controller))
    return controller.cast<PythonController*>()->name();
  if (py::hasattr(controller, "__name__")) return py::str(controller.attr("__name__"));
  return "python_controller";
}

void bind_controllers(py::module_& m) {
  bind_design_context(m);
  bind_measurement(m);
  py::class_<PythonController, PythonControllerTrampoline>(
      m, "Controller",
      "Base of a controller written in Python. Define output(self, t, plant) returning (u_x, "
      "u_m) or a ControllerOutput; optionally design(self, context), name(self), "
      "parameters(self).")
      .def(py::init<>())
      .def("name", &PythonController::name)
      .def("parameters", [](const PythonController& c) { return to_python(c.parameters()); })
      .def("design", &PythonController::design, py::arg("context"));
  m.def("register_controller", &register_controller, py::arg("name"), py::arg("factory"),
        py::arg("summary") = "a controller written in Python",
        "Registers a ctol.Controller subclass (or a function returning an instance) by name for "
        "this process: run(method=name) and scoreboard() fly a fresh instance per run.");
}

}  // namespace ctol::python
