#include "ctol/controllers/controller_registry.hpp"

#include <nlohmann/json.hpp>

#include "ctol/controllers/feedforward_reference.hpp"

namespace ctol {

std::unique_ptr<Controller> make_controller(const std::string& name, const DesignContext& context,
                                            const nlohmann::json& parameters,
                                            const std::string& path) {
  const ControllerType& entry = ControllerRegistry::instance().find(name);
  return entry.make(context, checked_parameters(parameters, entry.parameters, path));
}

ParameterList feedback_gain_parameters(const FeedbackGains& d) {
  // A gain of 1e6 (scaled units) is far beyond any design of this model.
  return {{.name = "eps1",
           .default_value = d.eps1,
           .description = "x loop of eq (25): eps1",
           .minimum = 0.0,
           .maximum = 1e6,
           .minimum_excluded = true},
          {.name = "beta1",
           .default_value = d.beta1,
           .description = "x loop of eq (25): beta1 (e_x' gain beta1/eps1)",
           .minimum = -1e6,
           .maximum = 1e6},
          {.name = "beta2",
           .default_value = d.beta2,
           .description = "x loop of eq (25): beta2 (e_x gain beta2/eps1^2)",
           .minimum = -1e6,
           .maximum = 1e6},
          {.name = "k",
           .type = ParameterType::numbers,
           .default_value = std::vector<double>(d.k.data(), d.k.data() + 4),
           .description = "pitch loop of eq (26): [k1, k2, k3, k4] on (e_z, e_z', theta - "
                          "theta_r, theta' - theta_r'), scaled units",
           .minimum = -1e6,
           .maximum = 1e6,
           .size = 4}};
}

FeedbackGains feedback_gains_from(const nlohmann::json& p) {
  const auto k = p["k"].get<std::vector<double>>();
  return {p["beta1"].get<double>(), p["beta2"].get<double>(), p["eps1"].get<double>(),
          Eigen::Vector4d(k[0], k[1], k[2], k[3])};
}

std::shared_ptr<const ConstantPitchReference> trim_pitch_reference(const DesignContext& c) {
  return std::make_shared<const ConstantPitchReference>(
      trim_level_flight(c.design_model, c.airspeed_mps).theta);
}

std::shared_ptr<const BoundedPitchReference> feedforward_of(const DesignContext& c) {
  if (c.feedforward) return c.feedforward;
  return feedforward_reference(c.design_model, c.command, c.airspeed_mps, c.inversion);
}

}  // namespace ctol
