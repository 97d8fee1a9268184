#include "ctol/control/controller.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {

std::vector<double> Controller::initial_state(double, const State&) const {
  return std::vector<double>(state_size(), 0.0);
}

nlohmann::json Controller::run_statistics() const {
  return nullptr;
}

double Controller::pitch_reference(double) const {
  throw InputError(fmt::format("controller '{}' has no pitch reference", name()));
}

ControllerOutput Controller::output_for(double t, const State& plant_state) const {
  if (state_size() != 0) {
    throw InputError(
        fmt::format("controller '{}' has a state of its own ({} entries): call evaluate() with it",
                    name(), state_size()));
  }
  return evaluate(t, measure(plant_state), command().at(t), {}, {});
}

Controls Controller::controls(double t, const State& plant_state) const {
  return output_for(t, plant_state).controls;
}

}  // namespace ctol
