#include "ctol/control/learning_update.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {

Eigen::MatrixXd matrix_exponential(const Eigen::MatrixXd& M) {
  if (M.rows() != M.cols()) throw InputError("matrix_exponential: the matrix is not square");
  if (!M.allFinite()) throw InputError("matrix_exponential: the matrix is not finite");
  const double norm = M.cwiseAbs().rowwise().sum().maxCoeff();  // the infinity norm
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const Eigen::MatrixXd A = M / std::ldexp(1.0, squarings);
  // Taylor to 18 terms: for ||A|| <= 1/2 the remainder is below 1e-25 of ||exp(A)||.
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(M.rows(), M.cols());
  Eigen::MatrixXd sum = term;
  for (int k = 1; k <= 18; ++k) {
    term = term * A / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) sum = sum * sum;
  return sum;
}

LearningModel discretise(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B,
                         const Eigen::MatrixXd& C, double step_s) {
  const Eigen::Index n = A.rows(), m = B.cols();
  if (A.cols() != n || B.rows() != n || C.cols() != n || n == 0 || m == 0 || C.rows() == 0) {
    throw InputError("discretise: the sizes of A, B and C do not fit");
  }
  if (!(step_s > 0.0) || !std::isfinite(step_s)) {
    throw InputError(fmt::format("discretise: the step {} s is not positive", step_s));
  }
  Eigen::MatrixXd augmented = Eigen::MatrixXd::Zero(n + m, n + m);
  augmented.topLeftCorner(n, n) = A * step_s;
  augmented.topRightCorner(n, m) = B * step_s;
  const Eigen::MatrixXd E = matrix_exponential(augmented);
  return {E.topLeftCorner(n, n), E.topRightCorner(n, m), C, step_s};
}

LearningModel tracking_learning_model(const NominalSystem& nominal, const FeedbackGains& gains,
                                      double step_s) {
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6, 6);
  Eigen::MatrixXd B = Eigen::MatrixXd::Zero(6, 2);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 6);
  // The x loop (25): exact on the design model, whose transform realises v_x.
  A(0, 1) = 1.0;
  A(1, 0) = -gains.beta2 / (gains.eps1 * gains.eps1);
  A(1, 1) = -gains.beta1 / gains.eps1;
  B(1, 0) = 1.0;
  C(0, 0) = 1.0;
  // The vertical and pitch loop: (24) closed by (26).
  A.block<4, 4>(2, 2) = nominal.A - nominal.B * gains.k.transpose();
  B.block<4, 1>(2, 1) = nominal.B;
  C(1, 2) = 1.0;
  return discretise(A, B, C, step_s);
}

Eigen::MatrixXd lifted_response(const LearningModel& model, std::size_t steps) {
  const Eigen::Index p = model.C.rows(), m = model.Gamma.cols();
  const auto N = static_cast<Eigen::Index>(steps);
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(p * N, m * N);
  // Markov parameters C Phi^(d-1) Gamma for a delay of d steps.
  std::vector<Eigen::MatrixXd> markov;
  Eigen::MatrixXd power = model.Gamma;
  for (Eigen::Index d = 1; d <= N; ++d) {
    markov.push_back(model.C * power);
    power = model.Phi * power;
  }
  for (Eigen::Index i = 1; i <= N; ++i) {   // output sample
    for (Eigen::Index j = 0; j < i; ++j) {  // input held over [t_j, t_j+1)
      G.block(p * (i - 1), m * j, p, m) = markov[static_cast<std::size_t>(i - j - 1)];
    }
  }
  return G;
}

NormOptimalUpdate::NormOptimalUpdate(LearningModel model, std::size_t steps, Eigen::MatrixXd W,
                                     Eigen::MatrixXd R, Eigen::MatrixXd S)
    : model_(std::move(model)),
      steps_(steps),
      W_(std::move(W)),
      R_(std::move(R)),
      S_(std::move(S)) {
  const Eigen::Index n = model_.Phi.rows(), m = model_.Gamma.cols(), p = model_.C.rows();
  if (steps_ == 0) throw InputError("norm-optimal update: the horizon has no step");
  if (model_.Phi.cols() != n || model_.Gamma.rows() != n || model_.C.cols() != n) {
    throw InputError("norm-optimal update: the model's sizes do not fit");
  }
  if (W_.rows() != p || W_.cols() != p || R_.rows() != m || R_.cols() != m || S_.rows() != m ||
      S_.cols() != m) {
    throw InputError("norm-optimal update: W must be p x p, R and S m x m");
  }
  if (!W_.allFinite() || !R_.allFinite() || !S_.allFinite() || !W_.isApprox(W_.transpose()) ||
      !R_.isApprox(R_.transpose()) || !S_.isApprox(S_.transpose())) {
    throw InputError("norm-optimal update: W, R and S must be finite and symmetric");
  }
  if (Eigen::LLT<Eigen::MatrixXd>(R_ + S_).info() != Eigen::Success) {
    throw InputError("norm-optimal update: R + S must be positive definite");
  }
  const Eigen::MatrixXd CWC = model_.C.transpose() * W_ * model_.C;
  K_.resize(steps_);
  Hinv_.resize(steps_);
  Eigen::MatrixXd P = CWC;  // P_N
  for (std::size_t k = steps_; k-- > 0;) {
    const Eigen::MatrixXd H = R_ + S_ + model_.Gamma.transpose() * P * model_.Gamma;
    Hinv_[k] = Eigen::LLT<Eigen::MatrixXd>(H).solve(Eigen::MatrixXd::Identity(m, m));
    K_[k] = Hinv_[k] * model_.Gamma.transpose() * P * model_.Phi;
    P = model_.Phi.transpose() * P * (model_.Phi - model_.Gamma * K_[k]) + CWC;
    P = 0.5 * (P + P.transpose());  // symmetric to rounding
  }
}

Eigen::MatrixXd NormOptimalUpdate::operator()(const Eigen::MatrixXd& error,
                                              const Eigen::MatrixXd& input) const {
  const Eigen::Index n = model_.Phi.rows(), m = model_.Gamma.cols(), p = model_.C.rows();
  const auto N = static_cast<Eigen::Index>(steps_);
  if (error.rows() != p || error.cols() != N + 1) {
    throw InputError(fmt::format("norm-optimal update: the error is {} x {}, not {} x {}",
                                 error.rows(), error.cols(), p, N + 1));
  }
  const bool has_input = input.size() > 0;
  if (has_input && (input.rows() != m || input.cols() != N)) {
    throw InputError(fmt::format("norm-optimal update: the input is {} x {}, not {} x {}",
                                 input.rows(), input.cols(), m, N));
  }
  if (!error.allFinite() || (has_input && !input.allFinite())) {
    throw InputError("norm-optimal update: the error or the input is not finite");
  }
  // The LQ tracking of s = -e with the linear input term 2 (S u_k)' du_k:
  //   du_k = -K_k x_k + Hinv_k (Gamma' b_k+1 - S u_k),
  //   b_N = C' W s_N,  b_k = (Phi - Gamma K_k)' b_k+1 + K_k' S u_k + C' W s_k.
  const Eigen::MatrixXd CW = model_.C.transpose() * W_;
  std::vector<Eigen::VectorXd> b(steps_ + 1);
  b[steps_] = -CW * error.col(N);
  for (Eigen::Index k = N - 1; k >= 0; --k) {
    const auto ku = static_cast<std::size_t>(k);
    b[ku] = (model_.Phi - model_.Gamma * K_[ku]).transpose() * b[ku + 1];
    if (has_input) b[ku] += K_[ku].transpose() * (S_ * input.col(k));
    if (k >= 1) b[ku] -= CW * error.col(k);
  }
  Eigen::MatrixXd du(m, N);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  for (Eigen::Index k = 0; k < N; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    Eigen::VectorXd a = model_.Gamma.transpose() * b[ku + 1];
    if (has_input) a -= S_ * input.col(k);
    const Eigen::VectorXd u = -K_[ku] * x + Hinv_[ku] * a;
    du.col(k) = u;
    x = model_.Phi * x + model_.Gamma * u;
  }
  return du;
}

std::vector<double> zero_phase_lowpass(std::span<const double> signal, double cutoff_hz,
                                       double step_s) {
  if (!(step_s > 0.0) || !std::isfinite(step_s)) {
    throw InputError(fmt::format("Q filter: the step {} s is not positive", step_s));
  }
  const double nyquist = 0.5 / step_s;
  if (!(cutoff_hz > 0.0) || !(cutoff_hz < nyquist)) {
    throw InputError(
        fmt::format("Q filter: the cutoff {} Hz must lie in (0, {}) Hz, the "
                    "Nyquist frequency of the {} s step",
                    cutoff_hz, nyquist, step_s));
  }
  const std::size_t n = signal.size();
  if (n < 2) return {signal.begin(), signal.end()};
  // The biquad of the second-order Butterworth by the bilinear transform, prewarped.
  const double K = std::tan(std::numbers::pi * cutoff_hz * step_s);
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * K + K * K);
  const double b0 = K * K * norm, b1 = 2.0 * b0, b2 = b0;
  const double a1 = 2.0 * (K * K - 1.0) * norm;
  const double a2 = (1.0 - std::numbers::sqrt2 * K + K * K) * norm;
  // Odd reflection over ten time constants 1/(2 pi fc) of the filter (at most the signal).
  const auto time_constants =
      static_cast<std::size_t>(std::ceil(10.0 / (2.0 * std::numbers::pi * cutoff_hz * step_s)));
  const std::size_t pad = std::min(n - 1, std::max<std::size_t>(time_constants, 6));
  std::vector<double> x;
  x.reserve(n + 2 * pad);
  for (std::size_t i = pad; i >= 1; --i) x.push_back(2.0 * signal[0] - signal[i]);
  x.insert(x.end(), signal.begin(), signal.end());
  for (std::size_t i = 1; i <= pad; ++i) x.push_back(2.0 * signal[n - 1] - signal[n - 1 - i]);
  // One pass, started at rest on the first value (the DC gain is 1).
  const auto pass = [&](std::vector<double>& v) {
    double x1 = v.front(), x2 = v.front(), y1 = v.front(), y2 = v.front();
    for (double& value : v) {
      const double y = b0 * value + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
      x2 = x1;
      x1 = value;
      y2 = y1;
      y1 = y;
      value = y;
    }
  };
  pass(x);
  std::reverse(x.begin(), x.end());
  pass(x);
  std::reverse(x.begin(), x.end());
  return {x.begin() + static_cast<std::ptrdiff_t>(pad),
          x.begin() + static_cast<std::ptrdiff_t>(pad + n)};
}

SampledSignal::SampledSignal(double t0_s, double step_s, std::vector<double> values)
    : t0_(t0_s), h_(step_s), values_(std::move(values)) {
  if (!(h_ > 0.0) || !std::isfinite(h_) || !std::isfinite(t0_)) {
    throw InputError("learned signal: the step must be positive and the start finite");
  }
  if (values_.empty()) throw InputError("learned signal: no values");
  for (const double v : values_) {
    if (!std::isfinite(v)) throw InputError("learned signal: a value is not finite");
  }
  // The natural spline's second derivatives: M_0 = M_n-1 = 0 and
  // M_i-1 + 4 M_i + M_i+1 = 6 (y_i+1 - 2 y_i + y_i-1) / h^2, by the Thomas algorithm.
  const std::size_t n = values_.size();
  curvature_.assign(n, 0.0);
  if (n < 3) return;
  const std::size_t inner = n - 2;
  std::vector<double> c(inner), d(inner);
  for (std::size_t i = 0; i < inner; ++i) {
    const double rhs = 6.0 * (values_[i + 2] - 2.0 * values_[i + 1] + values_[i]) / (h_ * h_);
    const double diagonal = 4.0 - (i > 0 ? c[i - 1] : 0.0);
    c[i] = 1.0 / diagonal;
    d[i] = (rhs - (i > 0 ? d[i - 1] : 0.0)) / diagonal;
  }
  for (std::size_t i = inner; i-- > 0;) {
    curvature_[i + 1] = d[i] - (i + 1 < inner ? c[i] * curvature_[i + 2] : 0.0);
  }
}

double SampledSignal::at(double t) const {
  const std::size_t n = values_.size();
  const double u = (t - t0_) / h_ - 0.5;  // in steps from the first point
  const double last = static_cast<double>(n - 1);
  if (n == 1) return values_[0];
  // The end slopes of the natural spline (its second derivative is 0 there).
  const auto slope_at_start = [&] {
    return (values_[1] - values_[0]) / h_ - h_ * curvature_[1] / 6.0;
  };
  const auto slope_at_end = [&] {
    return (values_[n - 1] - values_[n - 2]) / h_ + h_ * curvature_[n - 2] / 6.0;
  };
  if (u < 0.0) return values_[0] + slope_at_start() * h_ * std::max(u, -0.5);
  if (u >= last) return values_[n - 1] + slope_at_end() * h_ * std::min(u - last, 0.5);
  const auto i = static_cast<std::size_t>(u);
  const double s = u - static_cast<double>(i), r = 1.0 - s;
  return r * values_[i] + s * values_[i + 1] +
         h_ * h_ / 6.0 * ((r * r * r - r) * curvature_[i] + (s * s * s - s) * curvature_[i + 1]);
}

double SampledSignal::max_abs() const {
  double largest = 0.0;
  for (const double v : values_) largest = std::max(largest, std::abs(v));
  return largest;
}

LearningTrackingController::LearningTrackingController(
    TrackingController base, std::shared_ptr<const SampledSignal> correction_x,
    std::shared_ptr<const SampledSignal> correction_z, std::string name,
    std::shared_ptr<const nlohmann::json> learning)
    : base_(std::move(base)),
      x_(std::move(correction_x)),
      z_(std::move(correction_z)),
      name_(std::move(name)),
      learning_(std::move(learning)) {}

Demand LearningTrackingController::demand(double t, const State& state,
                                          const CommandPoint& command) const {
  Demand d = base_.demand(t, state, command);
  if (x_) d.v_x += x_->at(t);
  if (z_) d.v_z += z_->at(t);
  return d;
}

ControllerOutput LearningTrackingController::output(double t, const Measurement& plant,
                                                    const CommandPoint& command) const {
  const Demand d = demand(t, plant.state, command);
  return {transform_controls(base_.model(), plant.state, plant.path, d), d};
}

nlohmann::json LearningTrackingController::parameters() const {
  nlohmann::json p = base_.parameters();
  p["learning"] = learning_ ? *learning_ : nlohmann::json::object();
  return p;
}

}  // namespace ctol
