// "naive_inversion" (refs 1-2): the transform (13)-(14) with PD loops on x and z and nothing on
// theta, whose zero dynamics the paper shows unstable.
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/controllers/methods.hpp"

namespace ctol {
namespace {

std::unique_ptr<Controller> make_naive_inversion(const DesignContext& c, const nlohmann::json& p) {
  return std::make_unique<TrackingController>(c.design_model, c.command, feedback_gains_from(p),
                                              trim_pitch_reference(c), "naive_inversion");
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "naive_inversion",
               .summary = "transform (13)-(14), PD on x and z, nothing on theta (refs 1-2); "
                          "default poles -2 and -4 on both outputs",
               .parameters = feedback_gain_parameters(naive_inversion_gains()),
               .make = make_naive_inversion,
               .rank = 10});

}  // namespace ctol
