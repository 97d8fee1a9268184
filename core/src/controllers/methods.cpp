#include "ctol/controllers/methods.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/errors.hpp"

namespace ctol {

Method method_from_string(std::string_view name) {
  for (const Method m : all_methods()) {
    if (name == to_string(m)) return m;
  }
  throw InputError(
      fmt::format("unknown method '{}' (naive_inversion, approximate_minimum_phase, feedback_only, "
                  "feedforward_feedback)",
                  name));
}

const char* to_string(Method method) {
  switch (method) {
    case Method::naive_inversion:
      return "naive_inversion";
    case Method::approximate_minimum_phase:
      return "approximate_minimum_phase";
    case Method::feedback_only:
      return "feedback_only";
    case Method::feedforward_feedback:
      break;
  }
  return "feedforward_feedback";
}

std::vector<Method> all_methods() {
  return {Method::naive_inversion, Method::approximate_minimum_phase, Method::feedback_only,
          Method::feedforward_feedback};
}

FeedbackGains naive_inversion_gains() {
  // (s + 2)(s + 4) on e_x (eps1 = 1, beta1 = 6, beta2 = 8, as the paper's Fig 6 x loop) and the
  // same on e_z (v_z = z_c'' - 8 e_z - 6 e_z'), nothing on theta.
  return {6.0, 8.0, 1.0, Eigen::Vector4d(8.0, 6.0, 0.0, 0.0)};
}

std::shared_ptr<const BoundedPitchReference> feedforward_reference(
    const ScaledModel& design_model, std::shared_ptr<const Command> command, double airspeed_mps,
    const InversionOptions& options) {
  const InternalDynamics dynamics(design_model, std::move(command), airspeed_mps);
  return std::make_shared<const BoundedPitchReference>(invert_picard(dynamics, options));
}

std::unique_ptr<Controller> make_feedforward_controller(
    const ScaledModel& design_model, std::shared_ptr<const Command> command,
    std::shared_ptr<const BoundedPitchReference> feedforward,
    const std::optional<FeedbackGains>& gains) {
  DesignContext context{.design_model = design_model, .command = std::move(command)};
  context.feedforward = std::move(feedforward);
  nlohmann::json parameters = nlohmann::json::object();
  if (gains) parameters = to_json(*gains);
  return make_controller(to_string(Method::feedforward_feedback), context, parameters);
}

std::unique_ptr<Controller> make_controller(Method method, const ScaledModel& design_model,
                                            std::shared_ptr<const Command> command,
                                            const MethodSettings& settings) {
  DesignContext context{.design_model = design_model,
                        .command = std::move(command),
                        .airspeed_mps = settings.airspeed_mps};
  context.inversion = settings.inversion;
  nlohmann::json parameters = nlohmann::json::object();
  if (method == Method::approximate_minimum_phase) {
    parameters["lambda"] = settings.lambda;
    if (!std::isnan(settings.initial_thrust))
      parameters["initial_thrust"] = settings.initial_thrust;
  } else if (settings.gains) {
    parameters = to_json(*settings.gains);
  }
  return make_controller(to_string(method), context, parameters);
}

}  // namespace ctol
