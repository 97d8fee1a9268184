#include "ctol/scenario/design_context.hpp"

#include <utility>

#include "ctol/model/trim.hpp"

namespace ctol {

DesignContext design_context(const Scenario& scenario,
                             std::shared_ptr<const BoundedPitchReference> feedforward) {
  DesignContext context;
  context.design_model = design_model(scenario);
  context.command = scenario.command;
  context.airspeed_mps = design_airspeed_mps(scenario);
  if (scenario.initial_state == InitialStateKind::trim) {
    context.start_trim =
        trim_level_flight(scale(scenario.flown_aircraft), start_airspeed_mps(scenario));
  }
  if (scenario.actuators.mode != ActuatorMode::ideal) context.limits = scenario.actuators.limits;
  context.feedforward = std::move(feedforward);
  return context;
}

}  // namespace ctol
