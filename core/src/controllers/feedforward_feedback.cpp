// "feedforward_feedback": the paper's Fig 6 controller, eq (44), theta* from the stable
// inversion of the internal dynamics (41)-(42) along the command.
#include <memory>

#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/inversion/collocation_inversion.hpp"

namespace ctol {
namespace {

// The bounded solution by the method asked for. Picard's is the context's when it has one (it is
// shared between runs); where Picard has failed the context has none, and collocation is tried.
std::shared_ptr<const BoundedPitchReference> feedforward_by(const DesignContext& c,
                                                            InversionMethod method) {
  if (method == InversionMethod::picard) return feedforward_of(c);
  if (method == InversionMethod::picard_then_collocation && c.feedforward) return c.feedforward;
  const InternalDynamics dynamics(c.design_model, c.command, c.airspeed_mps);
  return std::make_shared<const BoundedPitchReference>(
      invert_bounded(dynamics, method, c.inversion));
}

std::unique_ptr<Controller> make_feedforward_feedback(const DesignContext& c,
                                                      const nlohmann::json& p) {
  const InversionMethod method = inversion_method_from_string(p["inversion"].get<std::string>());
  return std::make_unique<TrackingController>(c.design_model, c.command, feedback_gains_from(p),
                                              feedforward_by(c, method), "feedforward_feedback");
}

ParameterList feedforward_feedback_parameters() {
  ParameterList list = feedback_gain_parameters(printed_gains_with_feedforward());
  list.push_back({.name = "inversion",
                  .type = ParameterType::text,
                  .default_value = std::string("picard"),
                  .description = "the bounded solution theta*: picard (the paper's), collocation "
                                 "(Newton), or picard_then_collocation (collocation where Picard "
                                 "fails)",
                  .choices = inversion_method_names()});
  return list;
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "feedforward_feedback",
               .summary = "the paper's Fig 6 controller, eq (44): stable-inversion feedforward "
                          "theta* plus feedback; default the printed gains",
               .parameters = feedforward_feedback_parameters(),
               .make = make_feedforward_feedback,
               .rank = 40});

}  // namespace ctol
