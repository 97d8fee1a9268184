// The four built-in tracking methods as an enum, for the studies that name them in code: the
// paper's two controllers and the two alternatives it argues against. Each is a controller
// registered by name (controller_registry.hpp); make_controller(Method, ...) builds it through
// the registry. A new method is one new source in core/src/controllers/ that registers itself, not
// an entry here.
#pragma once

#include <limits>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "ctol/control/controller.hpp"
#include "ctol/control/tracking_controller.hpp"
#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

enum class Method {
  naive_inversion,            // refs 1-2: transform (13)-(14), PD on x and z, nothing on theta
  approximate_minimum_phase,  // refs 3, 5, 17: designed with eps = 0, exact linearisation
  feedback_only,              // the paper's Fig 2 controller, eqs (25)-(26)
  feedforward_feedback,       // the paper's Fig 6 controller, eq (44) with stable inversion
};

// "naive_inversion", ... ; InputError naming the four for anything else (another registered
// controller has a name but no enum value).
Method method_from_string(std::string_view name);
const char* to_string(Method method);
std::vector<Method> all_methods();

struct MethodSettings {
  double airspeed_mps = 130.0;  // the level speed of the trim theta* and of the inversion
  // The gains of the paper's controllers (default: the printed ones for the method; for
  // naive_inversion, PD poles at -2 and -4 on both outputs).
  std::optional<FeedbackGains> gains;
  double lambda = 2.0;  // approximate_minimum_phase: error poles (s + lambda)^4
  // approximate_minimum_phase: u_x of its thrust state at the start (default: the level trim
  // of the eps = 0 design model at airspeed_mps).
  double initial_thrust = std::numeric_limits<double>::quiet_NaN();
  InversionOptions inversion;  // feedforward_feedback
};

FeedbackGains naive_inversion_gains();

// The feedforward theta*(t) of eq (40): stable inversion (Picard) of the design model's
// internal dynamics (41)-(42) along the command.
std::shared_ptr<const BoundedPitchReference> feedforward_reference(
    const ScaledModel& design_model, std::shared_ptr<const Command> command, double airspeed_mps,
    const InversionOptions& options = {});

// The controller of `method`, designed on `design_model`, tracking `command`. Throws what the
// design throws (InversionError when the inversion fails, InputError for bad settings).
std::unique_ptr<Controller> make_controller(Method method, const ScaledModel& design_model,
                                            std::shared_ptr<const Command> command,
                                            const MethodSettings& settings = {});

// The same with a feedforward already computed (feedforward_feedback only; it is the costly
// part, shared between runs on one design model and command).
std::unique_ptr<Controller> make_feedforward_controller(
    const ScaledModel& design_model, std::shared_ptr<const Command> command,
    std::shared_ptr<const BoundedPitchReference> feedforward,
    const std::optional<FeedbackGains>& gains = std::nullopt);

}  // namespace ctol
