// A linear LQR autopilot entered in the scoreboard from outside the suite: the first controller a
// flight-control engineer would try, and one the paper does not have. The aircraft's equations
// (6)-(8) are linearised about the level trim at the scenario's speed by central differences of
// ctol::state_derivative in the state (x, x', z, z', theta, theta') and the controls (u_x, u_m),
// the gains come from the suite's CARE (ctol::design_lqr) with Bryson's-rule weights, and the law
// acts on the controls directly, with no control transform:
//
//   u = u_trim - K (s - s_ref(t)),   s_ref = (x_c, x_c', z_c, z_c', theta_trim, 0).
//
// Built against the installed package, its program is the scoreboard with this controller beside
// the built-in ones (docs/extending.md, An outside controller).
#include <memory>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <ctol/controllers/controller_registry.hpp>
#include <ctol/linalg/care.hpp>
#include <ctol/model/dynamics.hpp>
#include <ctol/model/trim.hpp>
#include <ctol/scoreboard/scoreboard.hpp>

namespace {

// Bryson's rule: each weight is one over the square of the largest acceptable value, in the
// scaled units of the model (positions and speeds over g; angles in rad, u_m in 1/s^2).
constexpr double kDegree = 3.14159265358979323846 / 180.0;
constexpr double kMaxDeviation[6] = {10.0, 2.0, 5.0, 2.0, 5.0 * kDegree, 5.0 * kDegree};  // SI
constexpr double kMaxThrust = 0.05;      // u_x: 5 % of the weight
constexpr double kMaxPitchAccel = 0.05;  // u_m, 1/s^2

class LqrAutopilot final : public ctol::StaticController {
 public:
  explicit LqrAutopilot(const ctol::DesignContext& context)
      : model_(context.design_model),
        command_(context.command),
        trim_(ctol::trim_level_flight(model_, context.airspeed_mps)) {
    const auto [A, B] = linearise();
    Eigen::Matrix<double, 6, 1> deviation_si;
    for (int i = 0; i < 6; ++i) deviation_si(i) = kMaxDeviation[i];
    const ctol::State deviation = ctol::state_from_si(deviation_si, model_.g);
    const Eigen::MatrixXd Q = deviation.cwiseInverse().cwiseAbs2().asDiagonal();
    const Eigen::MatrixXd R =
        Eigen::Vector2d(1.0 / (kMaxThrust * kMaxThrust), 1.0 / (kMaxPitchAccel * kMaxPitchAccel))
            .asDiagonal();
    gain_ = ctol::design_lqr(A, B, Q, R).K;
  }

  std::string name() const override { return "lqr_autopilot"; }
  nlohmann::json parameters() const override {
    return {{"trim_airspeed_mps", trim_.airspeed_mps}, {"trim_theta_rad", trim_.theta}};
  }
  const ctol::Command& command() const override { return *command_; }

  // `c` is command().at(t), which the simulation evaluates once for every user of it.
  ctol::ControllerOutput output(double, const ctol::Measurement& plant,
                                const ctol::CommandPoint& c) const override {
    ctol::State reference_si;
    reference_si << c.x, c.x_dot, c.z, c.z_dot, trim_.theta, 0.0;
    const ctol::State reference = ctol::state_from_si(reference_si, model_.g);
    const Eigen::Vector2d u =
        Eigen::Vector2d(trim_.controls.u_x, trim_.controls.u_m) - gain_ * (plant.state - reference);
    const ctol::Controls controls{.u_x = u(0), .u_m = u(1)};
    // What these controls ask of the design model, in g, for the logs.
    const ctol::State rate = ctol::state_derivative(model_, plant.state, controls);
    return {
        .controls = controls,
        .demand = {.v_x = rate(ctol::state_index::x_dot), .v_z = rate(ctol::state_index::z_dot)}};
  }

 private:
  // (A, B) of d/dt s = f(s, u) at the trim, by central differences.
  std::pair<Eigen::MatrixXd, Eigen::MatrixXd> linearise() const {
    Eigen::MatrixXd A(6, 6), B(6, 2);
    const ctol::State s0 = trim_.state;
    for (int j = 0; j < 6; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(s0(j)));
      ctol::State plus = s0, minus = s0;
      plus(j) += h;
      minus(j) -= h;
      A.col(j) = (ctol::state_derivative(model_, plus, trim_.controls) -
                  ctol::state_derivative(model_, minus, trim_.controls)) /
                 (2.0 * h);
    }
    for (int j = 0; j < 2; ++j) {
      const double h = 1e-6;
      ctol::Controls plus = trim_.controls, minus = trim_.controls;
      (j == 0 ? plus.u_x : plus.u_m) += h;
      (j == 0 ? minus.u_x : minus.u_m) -= h;
      B.col(j) =
          (ctol::state_derivative(model_, s0, plus) - ctol::state_derivative(model_, s0, minus)) /
          (2.0 * h);
    }
    return {A, B};
  }

  ctol::ScaledModel model_;
  std::shared_ptr<const ctol::Command> command_;
  ctol::TrimPoint trim_;
  Eigen::MatrixXd gain_;  // 2 x 6
};

}  // namespace

CTOL_REGISTER(ctol::ControllerRegistry,
              {.name = "lqr_autopilot",
               .summary = "LQR on the full state about the design speed's trim, no transform",
               .make = [](const ctol::DesignContext& context, const nlohmann::json&) {
                 return std::make_unique<LqrAutopilot>(context);
               }});
