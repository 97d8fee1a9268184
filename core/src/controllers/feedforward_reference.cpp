#include "ctol/controllers/feedforward_reference.hpp"

#include <utility>

namespace ctol {

std::shared_ptr<const BoundedPitchReference> feedforward_reference(
    const ScaledModel& design_model, std::shared_ptr<const Command> command, double airspeed_mps,
    const InversionOptions& options) {
  const InternalDynamics dynamics(design_model, std::move(command), airspeed_mps);
  return std::make_shared<const BoundedPitchReference>(invert_picard(dynamics, options));
}

}  // namespace ctol
