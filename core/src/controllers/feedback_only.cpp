// "feedback_only": the paper's Fig 2 controller, eqs (25)-(26), theta* the level trim.
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"

namespace ctol {
namespace {

std::unique_ptr<Controller> make_feedback_only(const DesignContext& c, const nlohmann::json& p) {
  return std::make_unique<TrackingController>(c.design_model, c.command, feedback_gains_from(p),
                                              trim_pitch_reference(c), "feedback_only");
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "feedback_only",
               .summary = "the paper's Fig 2 controller, eqs (25)-(26), theta* = level trim; "
                          "default the printed gains",
               .parameters = feedback_gain_parameters(printed_gains_feedback_only()),
               .make = make_feedback_only,
               .rank = 30});

}  // namespace ctol
