// "naive_inversion" (refs 1-2): the transform (13)-(14) with PD loops on x and z and nothing on
// theta, whose zero dynamics the paper shows unstable.
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"

namespace ctol {
namespace {

FeedbackGains naive_inversion_gains() {
  // (s + 2)(s + 4) on e_x (eps1 = 1, beta1 = 6, beta2 = 8, as the paper's Fig 6 x loop) and the
  // same on e_z (v_z = z_c'' - 8 e_z - 6 e_z'), nothing on theta.
  return {6.0, 8.0, 1.0, Eigen::Vector4d(8.0, 6.0, 0.0, 0.0)};
}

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
