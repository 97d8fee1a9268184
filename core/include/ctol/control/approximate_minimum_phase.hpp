// The alternative the paper argues against in words (refs 3, 5, 17: Hauser, Sastry and Meyer
// 1992; Benvenuti et al. 1994; Tomlin et al. 1995): design on the model with eps = 0, which is
// minimum phase, and apply the controller unchanged to the true (eps != 0) aircraft.
//
// With eps = 0 (so K1 = K2 = 0 too: both are proportional to eps0) the lift depends on theta only
// through alpha, not on u_m, and x, z have relative degree 4 once the thrust is extended twice:
// with q = (x', z', theta, theta', u_x, u_x') and the new inputs (u_m, w = u_x''),
//   y'' = a(q),  y''' = h3(q) = (da/dq) f0(q),  y'''' = L_f0 h3(q) + G(q) (u_m, w),
// f0 = (a, theta', 0, u_x', 0), G = [dh3/dtheta', dh3/du_x'] (the decoupling matrix). Exact
// linearisation puts each output's error on (s + lambda)^4:
//   (u_m, w) = G^-1 (y_c'''' - 4 lambda e''' - 6 lambda^2 e'' - 4 lambda^3 e' - lambda^4 e - L_f0
//   h3).
// The Lie derivatives are exact (nested dual numbers through eqs (6)-(10), dynamics.hpp).
#pragma once

#include <memory>

#include "ctol/control/controller.hpp"
#include "ctol/model/trim.hpp"

namespace ctol {

// The model with the elevator's lift removed: eps = K1 = K2/m = 0, every other constant kept
// (the trimmed lift curve a_l, c and the drag are the aircraft's).
ScaledModel minimum_phase_approximation(const ScaledModel& model);

// Level trim of a model with eps = 0 (where the transform (13) cannot be used): theta and u_x
// with x'' = z'' = 0 at gamma = 0, by Newton from theta = 0. Throws InputError if none.
TrimPoint level_trim_without_coupling(const ScaledModel& model, double airspeed_mps);

class ApproximateMinimumPhaseController final : public Controller {
 public:
  // `model` is the aircraft the design starts from (its eps is set to 0 here); `lambda` > 0 is
  // the error pole (1/s); the thrust state starts at `initial_thrust` (u_x, with u_x' = 0).
  ApproximateMinimumPhaseController(const ScaledModel& model,
                                    std::shared_ptr<const Command> command, double lambda,
                                    double initial_thrust);

  std::string name() const override { return "approximate_minimum_phase"; }
  nlohmann::json parameters() const override;
  const Command& command() const override { return *command_; }
  std::size_t state_size() const override { return 2; }  // (u_x, u_x')
  std::vector<double> initial_state(double t0, const State& plant_state) const override;
  // Throws TransformError where the decoupling matrix is singular.
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double> own_state,
                            std::span<double> own_state_derivative) const override;

  const ScaledModel& design_model() const { return design_; }
  double lambda() const { return lambda_; }

 private:
  ScaledModel design_;
  std::shared_ptr<const Command> command_;
  double lambda_;
  double initial_thrust_;
};

}  // namespace ctol
