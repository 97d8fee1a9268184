// The feedforward theta*(t) of eq (40): the stable inversion (Picard) of the design model's
// internal dynamics (41)-(42) along a command. The costly part of a feedforward controller's
// design, computed once and shared by the runs on one design model and command.
#pragma once

#include <memory>

#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// Throws InversionError when Picard finds no bounded solution.
std::shared_ptr<const BoundedPitchReference> feedforward_reference(
    const ScaledModel& design_model, std::shared_ptr<const Command> command, double airspeed_mps,
    const InversionOptions& options = {});

}  // namespace ctol
