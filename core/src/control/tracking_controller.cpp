#include "ctol/control/tracking_controller.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/eigenvalues.hpp"

namespace ctol {

Eigen::Vector4d printed_k() {
  return {-2.2361, -12.2245, -51.9616, -8.6262};
}

FeedbackGains printed_gains_feedback_only() {
  return {0.01, 0.2, 0.1, printed_k()};
}

FeedbackGains printed_gains_with_feedforward() {
  return {6.0, 8.0, 1.0, printed_k()};
}

State paper_initial_state(double speed_mps, double g) {
  State start;
  start << 0.0, speed_mps / g, 0.0, 0.0, kPaperInitialPitchRad, 0.0;
  return start;
}

State exact_initial_state(const State& start, const PitchReference& feedforward) {
  const PitchReferencePoint eta_s0 = feedforward.at(0.0);
  State exact = start;
  exact[state_index::theta] = eta_s0.theta;
  exact[state_index::theta_dot] = eta_s0.theta_dot;
  return exact;
}

nlohmann::json to_json(const FeedbackGains& g) {
  return {{"k", {g.k[0], g.k[1], g.k[2], g.k[3]}},
          {"beta1", g.beta1},
          {"beta2", g.beta2},
          {"eps1", g.eps1}};
}

LqrDesign design_pitch_loop(const NominalSystem& nominal, const LqrWeights& weights) {
  return design_lqr(nominal.A, nominal.B, weights.Q, Eigen::Matrix<double, 1, 1>(weights.R));
}

Eigen::Vector4d lqr_k(const NominalSystem& nominal, const LqrWeights& weights) {
  return design_pitch_loop(nominal, weights).K.row(0).transpose();
}

double max_real_pole(const NominalSystem& nominal, const Eigen::Vector4d& k) {
  const Eigen::Matrix4d closed = nominal.A - nominal.B * k.transpose();
  const Eigen::VectorXcd poles = eigenvalues(closed).values;
  double max_real = -1e300;
  for (Eigen::Index i = 0; i < poles.size(); ++i) max_real = std::max(max_real, poles[i].real());
  return max_real;
}

nlohmann::json ConstantPitchReference::describe() const {
  return {{"type", "constant"}, {"theta_rad", theta_}};
}

TrackingController::TrackingController(const ScaledModel& design_model,
                                       std::shared_ptr<const Command> command,
                                       const FeedbackGains& gains,
                                       std::shared_ptr<const PitchReference> pitch_reference,
                                       std::string name)
    : model_(design_model),
      command_(std::move(command)),
      gains_(gains),
      pitch_reference_(std::move(pitch_reference)),
      name_(std::move(name)) {
  if (!command_ || !pitch_reference_) {
    throw InputError("tracking controller: the command and the pitch reference must be given");
  }
  if (!(gains.eps1 > 0.0) || !(gains.beta1 > 0.0) || !(gains.beta2 > 0.0)) {
    // Eq (25) is exponentially stable only for beta1, beta2 > 0 and eps1 > 0.
    throw InputError(
        fmt::format("tracking controller: need eps1, beta1, beta2 > 0 (got {}, {}, {})", gains.eps1,
                    gains.beta1, gains.beta2));
  }
  if (!gains.k.allFinite()) throw InputError("tracking controller: gains k are not finite");
  x_rate_gain_ = gains.beta1 / gains.eps1;
  x_position_gain_ = gains.beta2 / (gains.eps1 * gains.eps1);
}

Demand TrackingController::demand(double t, const State& s) const {
  return demand(t, s, command_->at(t));
}

Demand TrackingController::demand(double t, const State& s, const CommandPoint& command) const {
  return demand(s, command, pitch_reference_->at(t));
}

Demand TrackingController::demand(const State& s, const CommandPoint& command,
                                  const PitchReferencePoint& r) const {
  using namespace state_index;
  const CommandPoint c = scaled(command, model_.g);
  const Eigen::Vector4d& k = gains_.k;
  Demand d;
  d.v_x = c.x_ddot - x_rate_gain_ * (s[x_dot] - c.x_dot) - x_position_gain_ * (s[x] - c.x);
  d.v_z = c.z_ddot - k[0] * (s[z] - c.z) - k[1] * (s[z_dot] - c.z_dot) -
          k[2] * (s[theta] - r.theta) - k[3] * (s[theta_dot] - r.theta_dot);
  return d;
}

ControllerOutput TrackingController::output(double t, const Measurement& plant,
                                            const CommandPoint& command) const {
  const PitchReferencePoint r = pitch_reference_->at(t);
  const Demand d = demand(plant.state, command, r);
  return {transform_controls(model_, plant.state, plant.path, d), d, r.theta};
}

nlohmann::json TrackingController::parameters() const {
  return {{"gains", to_json(gains_)},
          {"pitch_reference", pitch_reference_->describe()},
          {"command", command_->describe()}};
}

}  // namespace ctol
