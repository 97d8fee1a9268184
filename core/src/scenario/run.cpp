#include "ctol/scenario/run.hpp"

#include <utility>

#include <nlohmann/json.hpp>

#include "ctol/foundation/parameters.hpp"

namespace ctol {

RunController registered_controller(const std::string& name, const nlohmann::json& parameters,
                                    const std::string& path) {
  const ControllerType& entry = ControllerRegistry::instance().find(name);
  auto checked = std::make_shared<const nlohmann::json>(
      checked_parameters(parameters, entry.parameters, path));
  // A copy of the factory: a registry may grow (a Python controller registers at run time).
  return {name, [make = entry.make, checked](const DesignContext& context) {
            return make(context, *checked);
          }};
}

RunController registered_controller(const std::string& name) {
  return registered_controller(name, nlohmann::json::object());
}

Run make_run(Scenario scenario, RunController controller) {
  return {std::make_shared<const Scenario>(std::move(scenario)), std::move(controller)};
}

}  // namespace ctol
