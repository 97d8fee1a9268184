// The paper's feedforward + feedback controller with integral action on the tracking error: the
// loop of eqs (25)-(26), (44) holds an offset wherever the design model's trim differs from the
// aircraft's; the integral of e_z (and optionally e_x) removes it.
//
//   v_z = z_c'' - k_i xi_z - k1 e_z - k2 e_z' - k3 (theta - theta*) - k4 (theta' - theta*'),
//   xi_z' = e_z,
// the gains [k_i, k1..k4] = R^-1 B_a' P by LQR (the suite's CARE) on the nominal system (24)
// augmented with xi_z: A_a = [[0, e1'], [0, A]], B_a = (0, B), Q_a = diag(q_i, Q), R.
// Horizontally v_x of eq (25) minus k_x xi_x, xi_x' = e_x, when k_x > 0.
//
// Anti-windup by conditional integration: an integrator stops while the commanded thrust lies
// beyond the actuator limits the controller is given, and while its share of the demand is at
// its bound (|k xi| = integral_limit_g) with the error pushing it further out.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/model/actuators.hpp"

namespace ctol {

struct IntegralGains {
  FeedbackGains feedback;  // the x loop (25) and [k1..k4] of the augmented design
  double k_integral_z = 0.0;
  double k_integral_x = 0.0;  // 0: no horizontal integrator
};

// [k_i, k1..k4] by LQR on the nominal system augmented with the integral of e_z, weight
// `integral_weight` on xi_z, the paper's Q and R on the rest; the x loop is `x_loop`'s.
// DesignError (from the CARE) when there is no stabilising solution.
struct IntegralDesign {
  IntegralGains gains;
  LqrDesign lqr;  // of the augmented 5-state system
};
IntegralDesign design_integral_gains(const NominalSystem& nominal, const FeedbackGains& x_loop,
                                     double integral_weight, const LqrWeights& weights = {});

class IntegralTrackingController final : public Controller {
 public:
  // `limits`: the actuator limits of the plant it drives, for the anti-windup (none: only the
  // bound on the integrators' share, integral_limit_g, in g).
  IntegralTrackingController(const ScaledModel& design_model,
                             std::shared_ptr<const Command> command, const IntegralGains& gains,
                             std::shared_ptr<const PitchReference> pitch_reference,
                             double integral_limit_g, std::optional<ActuatorLimits> limits,
                             std::string name = "feedforward_feedback_integral");

  std::string name() const override { return name_; }
  nlohmann::json parameters() const override;
  const Command& command() const override { return tracking_.command(); }

  // (xi_z, xi_x), zero at the start.
  std::size_t state_size() const override { return 2; }
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double> own_state,
                            std::span<double> own_state_derivative) const override;

  bool has_pitch_reference() const override { return true; }
  double pitch_reference(double t) const override { return tracking_.pitch_reference(t); }
  const IntegralGains& gains() const { return gains_; }

 private:
  TrackingController tracking_;
  IntegralGains gains_;
  double integral_limit_g_;
  std::optional<ActuatorLimits> limits_;
  std::string name_;
};

}  // namespace ctol
