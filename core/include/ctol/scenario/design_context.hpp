// What a scenario tells the controller it is designed with: every controller of every program is
// designed in the context this one function builds, so a controller is the same controller
// wherever it flies a scenario.
#pragma once

#include <memory>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/scenario/scenario.hpp"

namespace ctol {

// The scenario's design model and command, its design airspeed, the flown aircraft's trim at the
// start when the scenario starts in trim, the plant's actuator limits when its actuators are
// limited, and `feedforward` (the stable inversion along the command, when the caller has it; a
// controller that needs it and finds none computes it).
DesignContext design_context(const Scenario& scenario,
                             std::shared_ptr<const BoundedPitchReference> feedforward = nullptr);

}  // namespace ctol
