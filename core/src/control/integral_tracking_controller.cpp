#include "ctol/control/integral_tracking_controller.hpp"

#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

// d/dt of one integrator: the error, unless the integrator's share k xi of the demand is at
// its bound and the error drives it further out, or the thrust is saturated.
double integrator_rate(double error, double integral, double gain, double limit_g, bool frozen) {
  if (frozen || gain == 0.0) return 0.0;
  const double share = gain * integral;
  if (std::abs(share) >= limit_g && share * (gain * error) > 0.0) return 0.0;
  return error;
}

}  // namespace

IntegralDesign design_integral_gains(const NominalSystem& nominal, const FeedbackGains& x_loop,
                                     double integral_weight, const LqrWeights& weights) {
  if (!(integral_weight > 0.0) || !std::isfinite(integral_weight)) {
    throw InputError(fmt::format("integral design: the weight on the integral {} must be positive",
                                 integral_weight));
  }
  Eigen::Matrix<double, 5, 5> A = Eigen::Matrix<double, 5, 5>::Zero();
  A(0, 1) = 1.0;  // xi_z' = e_z
  A.bottomRightCorner<4, 4>() = nominal.A;
  Eigen::Matrix<double, 5, 1> B = Eigen::Matrix<double, 5, 1>::Zero();
  B.tail<4>() = nominal.B;
  Eigen::Matrix<double, 5, 5> Q = Eigen::Matrix<double, 5, 5>::Zero();
  Q(0, 0) = integral_weight;
  Q.bottomRightCorner<4, 4>() = weights.Q;
  IntegralDesign design;
  design.lqr = design_lqr(A, B, Q, Eigen::Matrix<double, 1, 1>(weights.R));
  design.gains.feedback = x_loop;
  design.gains.k_integral_z = design.lqr.K(0, 0);
  design.gains.feedback.k = design.lqr.K.block<1, 4>(0, 1).transpose();
  return design;
}

IntegralTrackingController::IntegralTrackingController(
    const ScaledModel& design_model, std::shared_ptr<const Command> command,
    const IntegralGains& gains, std::shared_ptr<const PitchReference> pitch_reference,
    double integral_limit_g, std::optional<ActuatorLimits> limits, std::string name)
    : tracking_(design_model, std::move(command), gains.feedback, std::move(pitch_reference), name),
      gains_(gains),
      integral_limit_g_(integral_limit_g),
      limits_(limits),
      name_(std::move(name)) {
  if (!std::isfinite(gains.k_integral_z) || !std::isfinite(gains.k_integral_x) ||
      gains.k_integral_x < 0.0) {
    throw InputError(fmt::format(
        "integral controller: gains k_i {} (vertical) and {} (horizontal, >= 0) must be finite",
        gains.k_integral_z, gains.k_integral_x));
  }
  if (!(integral_limit_g > 0.0) || !std::isfinite(integral_limit_g)) {
    throw InputError(
        fmt::format("integral controller: the bound {} g on the integrators' share "
                    "must be positive",
                    integral_limit_g));
  }
}

ControllerOutput IntegralTrackingController::evaluate(double t, const Measurement& plant,
                                                      const CommandPoint& command,
                                                      std::span<const double> own,
                                                      std::span<double> own_derivative) const {
  using namespace state_index;
  const ScaledModel& model = tracking_.model();
  Demand d = tracking_.demand(t, plant.state, command);
  d.v_z -= gains_.k_integral_z * own[0];
  d.v_x -= gains_.k_integral_x * own[1];
  const Controls u = transform_controls(model, plant.state, plant.path, d);
  if (!own_derivative.empty()) {
    const CommandPoint c = scaled(command, model.g);
    const bool saturated =
        limits_ && (u.u_x > limits_->thrust_to_weight_max || u.u_x < limits_->thrust_to_weight_min);
    own_derivative[0] = integrator_rate(plant.state[z] - c.z, own[0], gains_.k_integral_z,
                                        integral_limit_g_, saturated);
    own_derivative[1] = integrator_rate(plant.state[x] - c.x, own[1], gains_.k_integral_x,
                                        integral_limit_g_, saturated);
  }
  return {u, d};
}

nlohmann::json IntegralTrackingController::parameters() const {
  nlohmann::json p = tracking_.parameters();
  p["k_integral_z"] = gains_.k_integral_z;
  p["k_integral_x"] = gains_.k_integral_x;
  p["integral_limit_g"] = integral_limit_g_;
  p["anti_windup"] = limits_ ? "conditional integration: thrust beyond its limits, share at bound"
                             : "conditional integration: share at bound";
  return p;
}

}  // namespace ctol
