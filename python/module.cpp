// The Python module ctol._core (the package ctol re-exports it): the suite's aircraft,
// scenarios, runs, scoreboard, falsification and building blocks, with NumPy arrays in and out
// (docs/python.md).
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
  m.doc() =
      "The ctol suite from Python: aircraft, scenarios, runs judged by their specification, the "
      "scoreboard, falsification of its requirements, and the building blocks of the paper's "
      "controller.";
  using namespace ctol::python;
  bind_errors(m);
  bind_model(m);
  bind_inversion(m);
  bind_scenarios(m);
  bind_controllers(m);
  bind_runs(m);
  bind_falsify(m);
}
