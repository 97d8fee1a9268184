// A run: a scenario and the controller that flies it. The controller is a registered name with
// its JSON parameters, or a factory of outside code (a Python controller, a program's own); either
// way it is built in the scenario's design context (design_context.hpp).
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/scenario/scenario.hpp"

namespace ctol {

struct RunController {
  std::string name;  // the registered name, or the name the runs of a factory are reported by
  ControllerFactory make;
};

// The registered controller `name` with `parameters`, checked now (InputError for an unknown
// name, ParameterError naming "PATH.KEY" for a bad parameter) and bound with every default filled
// in.
RunController registered_controller(const std::string& name, const nlohmann::json& parameters,
                                    const std::string& path = "parameters");
// The registered controller `name` with its default parameters.
RunController registered_controller(const std::string& name);

struct Run {
  std::shared_ptr<const Scenario> scenario;
  RunController controller;
};

Run make_run(Scenario scenario, RunController controller);

}  // namespace ctol
