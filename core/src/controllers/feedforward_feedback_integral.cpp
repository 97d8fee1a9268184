// "feedforward_feedback_integral": the paper's Fig 6 controller, eq (44), with the integral of
// the vertical tracking error, its gains by LQR on the augmented nominal system
// (integral_tracking_controller.hpp), and conditional integration as anti-windup.
#include <nlohmann/json.hpp>

#include "ctol/control/integral_tracking_controller.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/model/normal_form.hpp"

namespace ctol {
namespace {

std::unique_ptr<Controller> make_feedforward_feedback_integral(const DesignContext& c,
                                                               const nlohmann::json& p) {
  FeedbackGains x_loop = printed_gains_with_feedforward();
  x_loop.eps1 = p["eps1"].get<double>();
  x_loop.beta1 = p["beta1"].get<double>();
  x_loop.beta2 = p["beta2"].get<double>();
  IntegralGains gains = design_integral_gains(nominal_system(c.design_model, c.airspeed_mps),
                                              x_loop, p["integral_weight"].get<double>())
                            .gains;
  gains.k_integral_x = p["k_integral_x"].get<double>();
  return std::make_unique<IntegralTrackingController>(
      c.design_model, c.command, gains, feedforward_of(c), p["integral_limit_g"].get<double>(),
      c.limits, "feedforward_feedback_integral");
}

ParameterList integral_parameters() {
  const FeedbackGains x = printed_gains_with_feedforward();
  ParameterList list = feedback_gain_parameters(x);
  list.pop_back();  // k: the augmented LQR's, not a parameter
  list.push_back({.name = "integral_weight",
                  .default_value = 0.5,
                  .description = "LQR weight q_i on the integral of e_z (scaled units, beside "
                                 "the paper's Q = diag(0.5, 5, 1, 1), R = 0.1)",
                  .minimum = 0.0,
                  .maximum = 1e6,
                  .minimum_excluded = true});
  list.push_back({.name = "k_integral_x",
                  .default_value = 0.0,
                  .description = "gain on the integral of e_x in v_x (1/s^3; 0: none)",
                  .minimum = 0.0,
                  .maximum = 1e3});
  list.push_back({.name = "integral_limit_g",
                  .default_value = 1.0,
                  .description = "anti-windup: bound on each integrator's share of the demand, g",
                  .minimum = 0.0,
                  .maximum = 10.0,
                  .minimum_excluded = true});
  return list;
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "feedforward_feedback_integral",
               .summary = "eq (44) with the integral of e_z: gains by LQR on the augmented "
                          "system, conditional integration against windup",
               .parameters = integral_parameters(),
               .make = make_feedforward_feedback_integral,
               .rank = 45});

}  // namespace ctol
