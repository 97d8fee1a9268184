// Iterative learning control (ILC) of a manoeuvre flown again and again: the pieces of the
// update u_{j+1} = Q (u_j + L e_j) between two trials, and the paper's controller with the
// learned corrections of its desired accelerations (docs/iterative-learning.md).
//
// - L, the norm-optimal update (Amann, Owens and Rogers 1996) on a discrete linear model:
//   du = argmin |e_j + G du|^2_W + |du|^2_R = -(G' W G + R)^-1 G' W e_j, G the model's lifted
//   response, computed by a Riccati recursion backward over the trial and a pass forward, in
//   O(N n^3) for N samples, without forming G;
// - Q, a zero-phase low-pass: a Butterworth filter run forward and backward over the whole trial
//   (noncausal is allowed between trials);
// - the learned samples applied between the samples by a natural cubic spline (C^2, so the
//   integrator meets no jump).
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/control/tracking_controller.hpp"
#include "ctol/model/normal_form.hpp"

namespace ctol {

// A discrete linear time-invariant model with its input held over each step (zero-order hold):
// x_{k+1} = Phi x_k + Gamma u_k, y_k = C x_k, x_0 = 0.
struct LearningModel {
  Eigen::MatrixXd Phi;
  Eigen::MatrixXd Gamma;
  Eigen::MatrixXd C;
  double step_s = 0.0;
};

// exp(M) by scaling and squaring with a Taylor series (for the small matrices of the models).
Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& M);

// x' = A x + B u, y = C x held over `step_s`: Phi = exp(A h), Gamma = int_0^h exp(A s) ds B
// (from the exponential of the augmented matrix [[A, B], [0, 0]] h). InputError for sizes that do
// not fit or a step that is not positive.
LearningModel discretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& C, double step_s);

// The linearisation the learning uses, on the design model, in scaled units: inputs (u_x, u_z),
// the corrections of the desired accelerations (g); outputs (e_x, e_z) = (X - X_c, Z - Z_c)/g
// (s^2). Block diagonal: the x loop (25) exactly, e_x'' = -(beta1/eps1) e_x' - (beta2/eps1^2)
// e_x + u_x; and the nominal system (24) closed by the pitch loop (26), z^' = (A - B k') z^ +
// B u_z, e_z = z^_1. States (e_x, e_x', e_z, e_z', theta - theta_r, theta' - theta_r').
LearningModel tracking_learning_model(const NominalSystem& nominal, const FeedbackGains& gains,
                                      double step_s);

// The lifted response of `model` over `steps` steps: the (p steps) x (m steps) matrix G with
// block (i, j) = C Phi^(i-j) Gamma for i > j, 0 otherwise; output rows k = 1..steps, input
// columns k = 0..steps-1, each block sample-major (the p outputs of a sample together). For tests
// and small horizons: it takes (p m steps^2) doubles.
Eigen::MatrixXd lifted_response(const LearningModel& model, std::size_t steps);

// The norm-optimal update over a horizon of `steps` steps of `model`, with a penalty on the
// input itself (Gunnarsson and Norrloef 2001):
//   du = argmin_du sum_{k=1}^{N} |e_k + y_k|^2_W + sum_{k=0}^{N-1} (|du_k|^2_R + |u_k + du_k|^2_S),
// y the model's response to du from rest, u the input of the trial that gave e; in lifted form
//   du = -(G' W G + R + S)^-1 (G' W e + S u).
// With S = 0 it is the plain norm-optimal update, whose iteration converges to the model's
// inverse of the error, unbounded along the directions the model barely reaches (a nonminimum
// phase zero's, near the start); S > 0 makes the fixed point the bounded
// u = -(G' W G + S)^-1 G' W e_0, which leaves those directions alone. The Riccati gains are
// computed once (they do not depend on e or u); each update is one pass backward and one
// forward, O(N n^3). W (p x p) symmetric positive semidefinite, R and S (m x m) symmetric, R + S
// positive definite, S positive semidefinite (InputError otherwise).
class NormOptimalUpdate {
 public:
  NormOptimalUpdate(LearningModel model, std::size_t steps, Eigen::MatrixXd W, Eigen::MatrixXd R,
                    Eigen::MatrixXd S);
  // `error`: p x (steps + 1), column k the error at sample k (column 0, which no input reaches,
  // is not used); `input`: m x steps, the input that gave it (empty: zero). Returns du,
  // m x steps, column k held over [t_k, t_k+1).
  Eigen::MatrixXd operator()(const Eigen::MatrixXd& error,
                             const Eigen::MatrixXd& input = Eigen::MatrixXd()) const;
  std::size_t steps() const { return steps_; }
  const LearningModel& model() const { return model_; }

 private:
  LearningModel model_;
  std::size_t steps_;
  Eigen::MatrixXd W_, R_, S_;
  std::vector<Eigen::MatrixXd> K_;     // m x n feedback of the LQ tracking problem, per step
  std::vector<Eigen::MatrixXd> Hinv_;  // (R + S + Gamma' P_k+1 Gamma)^-1, m x m, per step
};

// The Q filter: a second-order Butterworth low-pass with its cutoff at `cutoff_hz` (bilinear,
// prewarped), run forward and backward, so that the result has no phase and |Q|^2 of the filter
// (-6 dB at the cutoff, 80 dB per decade beyond it); the ends are extended by odd reflection
// over ten time constants 1/(2 pi cutoff) of the filter (at most the signal's length) and each
// pass started at rest on its first value, so a constant passes unchanged and the ends keep
// their values and slopes. InputError unless 0 < cutoff < the Nyquist frequency 1/(2 step).
std::vector<double> zero_phase_lowpass(std::span<const double> signal, double cutoff_hz,
                                       double step_s);

// A learned signal: values u_k held, in the model, over [t0 + k h, t0 + (k + 1) h); applied at
// the middle of each interval, t0 + (k + 1/2) h, and between those points by a natural cubic
// spline (C^2); linear with the end slope for half a step past the ends, constant beyond.
class SampledSignal {
 public:
  SampledSignal(double t0_s, double step_s, std::vector<double> values);
  double at(double t) const;
  const std::vector<double>& values() const { return values_; }
  double t0_s() const { return t0_; }
  double step_s() const { return h_; }
  double max_abs() const;

 private:
  double t0_, h_;
  std::vector<double> values_;
  std::vector<double> curvature_;  // the spline's second derivatives at the points
};

// The paper's controller (25)-(26) or (44) with learned corrections added to its desired
// accelerations: v_x + u_x(t), v_z + u_z(t) (g), realised by the control transform of its
// design model. Without corrections (null) it is the TrackingController it holds, bit for bit.
class LearningTrackingController final : public StaticController {
 public:
  LearningTrackingController(TrackingController base,
                             std::shared_ptr<const SampledSignal> correction_x,
                             std::shared_ptr<const SampledSignal> correction_z,
                             std::string name = "iterative_learning",
                             std::shared_ptr<const nlohmann::json> learning = nullptr);

  Demand demand(double t, const State& state, const CommandPoint& command) const;
  ControllerOutput output(double t, const Measurement& plant,
                          const CommandPoint& command) const override;

  std::string name() const override { return name_; }
  // The base controller's, with "learning" (what the learning did: its settings and trials).
  nlohmann::json parameters() const override;
  const Command& command() const override { return base_.command(); }
  bool has_pitch_reference() const override { return true; }
  double pitch_reference(double t) const override { return base_.pitch_reference(t); }

  const TrackingController& base() const { return base_; }
  const std::shared_ptr<const SampledSignal>& correction_x() const { return x_; }
  const std::shared_ptr<const SampledSignal>& correction_z() const { return z_; }

 private:
  TrackingController base_;
  std::shared_ptr<const SampledSignal> x_, z_;
  std::string name_;
  std::shared_ptr<const nlohmann::json> learning_;
};

}  // namespace ctol
