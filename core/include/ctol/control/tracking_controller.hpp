// The tracking controller: the high-gain horizontal loop (25), the LQR vertical/pitch loop (26),
// an optional feedforward pitch reference (40), (44), and the control transform (13)-(14).
#pragma once

#include <memory>
#include <string>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/linalg/care.hpp"
#include "ctol/model/control_transform.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// v_x = x_c'' - (beta1/eps1) e_x' - (beta2/eps1^2) e_x                        eq (25)
// v_z = z_c'' - k1 e_z - k2 e_z' - k3 (theta - theta_r) - k4 (theta' - theta_r')  eq (26), (44)
// k = R^-1 B' P in scaled units (e_z = (Z - Z_c)/g).
struct FeedbackGains {
  double beta1 = 0.0;
  double beta2 = 0.0;
  double eps1 = 1.0;
  Eigen::Vector4d k = Eigen::Vector4d::Zero();
};

// The printed gains: [k1..k4] = [-2.2361, -12.2245, -51.9616, -8.6262] (both cases) with the
// x-loop of the feedback-only case (eps1 = 0.1, beta1 = 0.01, beta2 = 0.2) or of the
// feedforward case (eps1 = 1, beta1 = 6, beta2 = 8).
Eigen::Vector4d printed_k();
FeedbackGains printed_gains_feedback_only();
FeedbackGains printed_gains_with_feedforward();
nlohmann::json to_json(const FeedbackGains& gains);

// The initial state printed with Fig 6, (X, X', Z, Z', theta, theta') = (0, V, 0, 0,
// 0.0227 rad, 0): level trim as the paper gives it, at the command's speed V, scaled by g.
inline constexpr double kPaperInitialPitchRad = 0.0227;
State paper_initial_state(double speed_mps, double g);
class PitchReference;
// `start` with the pitch and pitch rate of the bounded solution at t = 0, (0, 0, 0, eta_s(0)) in
// error coordinates: where the paper's result 1 says tracking is exact.
State exact_initial_state(const State& start, const PitchReference& feedforward);

// The paper's LQR weights on (e_z, e_z', theta - theta*, theta'): Q = diag(0.5, 5, 1, 1), R = 0.1.
struct LqrWeights {
  Eigen::Matrix4d Q = Eigen::Vector4d(0.5, 5.0, 1.0, 1.0).asDiagonal();
  double R = 0.1;
};

// LQR for the nominal system (24): k = R^-1 B' P with P from eq (27).
LqrDesign design_pitch_loop(const NominalSystem& nominal, const LqrWeights& weights = {});
Eigen::Vector4d lqr_k(const NominalSystem& nominal, const LqrWeights& weights = {});
// The largest real part of the poles of A - B k' of (24): below 0 when the gains k stabilise the
// nominal system.
double max_real_pole(const NominalSystem& nominal, const Eigen::Vector4d& k);

// Pitch reference for the pitch loop: theta_r(t), theta_r'(t).
struct PitchReferencePoint {
  double theta = 0.0;
  double theta_dot = 0.0;
};
class PitchReference {
 public:
  virtual ~PitchReference() = default;
  virtual PitchReferencePoint at(double t) const = 0;
  // What it is, for the metrics: {"type": ..., ...}.
  virtual nlohmann::json describe() const = 0;
};

// Feedback only, eq (26): the trim pitch theta* of the commanded speed, theta_r' = 0.
class ConstantPitchReference final : public PitchReference {
 public:
  explicit ConstantPitchReference(double theta) : theta_(theta) {}
  PitchReferencePoint at(double) const override { return {theta_, 0.0}; }
  nlohmann::json describe() const override;

 private:
  double theta_;
};

// The paper's two-degree-of-freedom controller: eqs (25)-(26), or (44) with a feedforward pitch
// reference, through the control transform (13)-(14) of its design model. It owns everything it
// uses (the command and the reference are shared, immutable).
class TrackingController final : public StaticController {
 public:
  TrackingController(const ScaledModel& design_model, std::shared_ptr<const Command> command,
                     const FeedbackGains& gains,
                     std::shared_ptr<const PitchReference> pitch_reference,
                     std::string name = "tracking_controller");

  // The desired accelerations of eqs (25)-(26) (or (44) with a feedforward reference), for the
  // command at t (SI); the first form evaluates it.
  Demand demand(double t, const State& state) const;
  Demand demand(double t, const State& state, const CommandPoint& command) const;
  // The demand and the controls that realise it on the design model (eqs (13)-(14)); throws
  // TransformError.
  ControllerOutput output(double t, const Measurement& plant,
                          const CommandPoint& command) const override;

  std::string name() const override { return name_; }
  nlohmann::json parameters() const override;
  const Command& command() const override { return *command_; }
  bool has_pitch_reference() const override { return true; }
  double pitch_reference(double t) const override { return pitch_reference_->at(t).theta; }

  const ScaledModel& model() const { return model_; }
  const FeedbackGains& gains() const { return gains_; }
  const PitchReference& reference() const { return *pitch_reference_; }

 private:
  Demand demand(const State& state, const CommandPoint& command,
                const PitchReferencePoint& reference) const;

  ScaledModel model_;
  std::shared_ptr<const Command> command_;
  FeedbackGains gains_;
  std::shared_ptr<const PitchReference> pitch_reference_;
  std::string name_;
  double x_position_gain_, x_rate_gain_;
};

}  // namespace ctol
