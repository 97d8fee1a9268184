// Commands (a registered type and its parameters; evaluated on arrays of times) and the stable
// inversion of a command, eqs (40)-(42): theta*(t) on its grid and between the nodes.
#include <filesystem>

#include "bindings.hpp"
#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/reference/command_registry.hpp"

namespace ctol::python {
namespace {

// The command at every time of `times`, SI: {x, x_dot, x_ddot, z, z_dot, z_ddot}.
py::dict command_at(const CommandHandle& c, py::handle times) {
  const auto t = doubles_of(times);
  const py::ssize_t n = t.size();
  std::vector<py::ssize_t> shape(t.shape(), t.shape() + t.ndim());
  py::array_t<double> columns[6] = {py::array_t<double>(shape), py::array_t<double>(shape),
                                    py::array_t<double>(shape), py::array_t<double>(shape),
                                    py::array_t<double>(shape), py::array_t<double>(shape)};
  double* out[6];
  for (int k = 0; k < 6; ++k) out[k] = columns[k].mutable_data();
  for (py::ssize_t i = 0; i < n; ++i) {
    const CommandPoint p = c.command->at(t.data()[i]);
    const double values[6] = {p.x, p.x_dot, p.x_ddot, p.z, p.z_dot, p.z_ddot};
    for (int k = 0; k < 6; ++k) out[k][i] = values[k];
  }
  const char* names[6] = {"x_m", "x_dot_mps", "x_ddot_mps2", "z_m", "z_dot_mps", "z_ddot_mps2"};
  py::dict d;
  for (int k = 0; k < 6; ++k) d[names[k]] = columns[k];
  return d;
}

// theta*(t) and theta*'(t) at every time of `times`.
py::tuple inversion_at(const InversionHandle& h, py::handle times) {
  const auto t = doubles_of(times);
  std::vector<py::ssize_t> shape(t.shape(), t.shape() + t.ndim());
  py::array_t<double> theta(shape), theta_dot(shape);
  for (py::ssize_t i = 0; i < t.size(); ++i) {
    const PitchReferencePoint p = h.reference->at(t.data()[i]);
    theta.mutable_data()[i] = p.theta;
    theta_dot.mutable_data()[i] = p.theta_dot;
  }
  return py::make_tuple(theta, theta_dot);
}

InversionHandle invert(const ScaledModel& model, const CommandHandle& command, double airspeed_mps,
                       const InversionOptions& options) {
  py::gil_scoped_release release;
  return {feedforward_reference(model, command.command, airspeed_mps, options)};
}

void bind_inversion_result(py::module_& m) {
  py::class_<InversionHandle>(m, "Inversion",
                              "The bounded solution theta*(t) of the stable inversion (Picard).")
      .def_property_readonly(
          "t", [](const InversionHandle& h) { return array_of(h.reference->solution().grid.t); },
          "The grid's nodes, s.")
      .def_property_readonly(
          "theta", [](const InversionHandle& h) { return array_of(h.reference->solution().theta); },
          "theta* at the nodes, rad.")
      .def_property_readonly(
          "theta_dot",
          [](const InversionHandle& h) { return array_of(h.reference->solution().theta_dot); },
          "theta*' at the nodes, rad/s.")
      .def_property_readonly(
          "trim_theta", [](const InversionHandle& h) { return h.reference->solution().trim_theta; })
      .def_property_readonly(
          "history",
          [](const InversionHandle& h) {
            py::list list;
            for (const InversionIteration& i : h.reference->solution().history)
              list.append(to_python(to_json(i)));
            return list;
          },
          "Each iteration: {iteration, update_rad, residual_41}.")
      .def("at", &inversion_at, py::arg("t"),
           "(theta*, theta*') at times t (a number or an array), between the nodes by the quintic "
           "Hermite the feedforward uses; level trim outside the grid.");
}

}  // namespace

void bind_inversion(py::module_& m) {
  py::class_<CommandHandle>(m, "Command", "An output command (X_c, Z_c) with two derivatives.")
      .def(
          "at", &command_at, py::arg("t"),
          "The command at times t, SI: {x_m, x_dot_mps, x_ddot_mps2, z_m, z_dot_mps, z_ddot_mps2}, "
          "each of t's shape.")
      .def_property_readonly("breakpoints",
                             [](const CommandHandle& c) { return c.command->breakpoints(); })
      .def("describe", [](const CommandHandle& c) { return to_python(c.command->describe()); });
  m.def(
      "make_command",
      [](const std::string& type, py::handle parameters, const std::filesystem::path& folder) {
        return CommandHandle{make_command(type, json_of(parameters, "parameters"), folder)};
      },
      py::arg("type"), py::arg("parameters") = py::dict(), py::arg("folder") = "",
      "The registered command `type` with its parameters (checked; ParameterError naming the "
      "path); `folder` resolves relative paths in them.");
  py::class_<InversionOptions>(m, "InversionOptions")
      .def(py::init<>())
      .def_readwrite("step_s", &InversionOptions::step_s)
      .def_readwrite("tolerance_rad", &InversionOptions::tolerance_rad)
      .def_readwrite("truncation_tolerance", &InversionOptions::truncation_tolerance)
      .def_readwrite("max_iterations", &InversionOptions::max_iterations);
  bind_inversion_result(m);
  m.def("stable_inversion", &invert, py::arg("model"), py::arg("command"), py::arg("airspeed_mps"),
        py::arg("options") = InversionOptions{},
        "The stable inversion of the internal dynamics (41)-(42) along the command, linearised "
        "at the level trim of airspeed_mps (InversionError when it has no bounded solution).");
}

}  // namespace ctol::python
