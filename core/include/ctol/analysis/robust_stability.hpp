// The paper's own tracking result, measured: Assumptions 1 and 2 and the ultimate bound of
// result 2 ("Tracking Control Result", eqs (28)-(32)), evaluated numerically along a command.
//
// What the OCR'd paper leaves out, and what is derived here instead:
// - g^ of (29) is never written out. With e_x = e_x' = 0 it is g^(0, 0, z^, Y_c(t)) =
//   F(z^, t) - A_c z^, F the exact closed-loop vector field of z^ = (e_z, e_z', theta - theta*,
//   theta') under (25)-(26) through the transform (13)-(14), A_c = A - B K of the nominal system
//   (24). The transform realises the demand, so e_z'' = v_z~ = -K z^ exactly and only the pitch
//   row of g^ is nonzero.
// - Q^ = Q + P B R^-1 B' P is the matrix with A_c' P + P A_c = -Q^ when P solves the CARE (27)
//   and K = R^-1 B' P. For gains that are not the LQR gains of this nominal system (the printed
//   ones are LQR gains of another one, docs/reconstruction.md, deviation 10) the same role is
//   played by the P of A_c' P + P A_c = -(Q + K' R K): then Q^ = Q + K' R K, which for the LQR K is
//   the same matrix, since K' R K = P B R^-1 R R^-1 B' P.
// - The ultimate bound prints as "b > lambda_max rho beta / (2 lambda_min)" with beta undefined.
//   Derivation by the comparison method (the paper cites its own refs 19-21; the constants are
//   those of Khalil's lemma, Nonlinear Systems, ch. 9, for perturbations bounded by
//   gamma(t) |x| + delta(t)), with lmin, lmax the extreme eigenvalues of P and
//   ||g^(z^)|| <= gamma ||z^|| + delta on ||z^|| < r:
//     V = z^' P z^:   V' = -z^' Q^ z^ + 2 z^' P g^
//                        <= -lmin(Q^) |z|^2 + 2 lmax |z| (gamma |z| + delta);
//     W = sqrt(V), with lmin |z|^2 <= V <= lmax |z|^2:
//     W' <= -(1/2) (lmin(Q^)/lmax - 2 gamma lmax/lmin) W + (lmax/sqrt(lmin)) delta
//         = -(alpha + (k - gamma) lmax/lmin) W + (lmax/sqrt(lmin)) delta,
//     alpha = (1/2) (lmin(Q^)/lmax - 2 k lmax/lmin), positive exactly when
//     k < k_max = lmin lmin(Q^) / (2 lmax^2). With int_s^t (gamma - k) <= c for all t >= s >= 0
//     the transition factor is at most rho e^{-alpha (t - s)}, rho = exp(lmax c / lmin), so
//     |z(t)| <= sqrt(lmax/lmin) rho e^{-alpha t} |z(0)| + b,
//     b = rho lmax sup delta / (alpha lmin),
//   which is the paper's expression with beta = 2 sup delta / alpha. The bound is only valid
//   while z^ stays in the ball, which it does from small enough initial states when b < r:
//   that is the printed condition sup delta < lmin alpha r / (lmax rho). |e_z| <= |z^| <= b
//   (scaled), times g in metres.
// - The paper prints the integral condition from 0 only (int_0^t gamma <= k t + c); the lemma
//   needs it on every interval [s, t], so c here is max over s <= t of int_s^t (gamma - k), which
//   equals the printed one when gamma >= k throughout. Both are reported.
//
// gamma(t) of (31) is the sup over 0 < |z^| < r of |g^(z^,t) - g^(0,t)| / |z^|, estimated from
// samples on spheres of several radii along fixed directions (axes, their pairwise +-sums, a
// fixed-seed random set) plus the direction the Jacobian at 0 stretches most: a lower estimate
// of the sup. The largest Jacobian norm over the same points estimates the Lipschitz constant
// of (31) over all pairs in the (convex) ball: a cross-check, reported with the same analysis.
// Norms are Euclidean in the scaled coordinates of (24) (e_z in s^2, e_z' in s, angles in rad).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// Above this relative residual a Lyapunov solution is rejected.
inline constexpr double kLyapunovMaxRelativeResidual = 1e-10;

// A' X + X A + C = 0 by the vectorised (Kronecker) system (I (x) A' + A' (x) I) vec X = -vec C,
// for small n (n^2 unknowns). Residual ||A'X + XA + C||_F / (2 ||A'X||_F + ||C||_F). Throws
// InputError for bad sizes or entries, DesignError when the system is singular (A has
// eigenvalues with lambda_i + lambda_j = 0) or the residual is above the limit.
struct LyapunovSolution {
  Eigen::MatrixXd X;
  double relative_residual = 0.0;
};
LyapunovSolution solve_lyapunov(const Eigen::Ref<const Eigen::MatrixXd>& A,
                                const Eigen::Ref<const Eigen::MatrixXd>& C);

// The constants of the quadratic Lyapunov function V = z' P z that the result uses.
struct LyapunovBounds {
  double lambda_min_P = 0.0;
  double lambda_max_P = 0.0;
  double lambda_min_Q_hat = 0.0;
};
// k_max = lmin(P) lmin(Q^) / (2 lmax(P)^2): Assumption 2 needs k below it.
double admissible_k_max(const LyapunovBounds& bounds);
// alpha = (1/2) [lmin(Q^)/lmax(P) - 2 k lmax(P)/lmin(P)], the decay rate left after gamma.
double decay_rate_alpha(const LyapunovBounds& bounds, double k);
// b = rho lmax(P) sup delta / (alpha lmin(P)), rho = exp(log_rho): the ultimate bound on |z^|.
double ultimate_bound(const LyapunovBounds& bounds, double alpha, double log_rho, double sup_delta);

// Assumption 1 and the Lyapunov function: A_c, its eigenvalues, P and Q^.
struct PitchLoopCertificate {
  Eigen::Matrix4d A_c = Eigen::Matrix4d::Zero();
  Eigen::Vector4cd eigenvalues = Eigen::Vector4cd::Zero();  // of A_c, by ascending real part
  bool hurwitz = false;
  bool lqr_gains = false;  // K equals the LQR gains of this nominal system (to 1e-9 relative)
  std::string P_source;    // "care" (eq 27), "lyapunov", or "none" when A_c is not Hurwitz
  Eigen::Matrix4d P = Eigen::Matrix4d::Zero();
  Eigen::Matrix4d Q_hat = Eigen::Matrix4d::Zero();
  double relative_residual = 0.0;  // of A_c' P + P A_c + Q^ = 0
  LyapunovBounds bounds;
  double k_max = std::numeric_limits<double>::quiet_NaN();
};
// For v_z~ = -k' z^ on the nominal system: P from the CARE when k are its LQR gains, else from
// the Lyapunov equation. Throws DesignError (CARE or Lyapunov failure).
PitchLoopCertificate pitch_loop_certificate(const NominalSystem& nominal, const Eigen::Vector4d& k,
                                            const LqrWeights& weights);

// The exact closed loop of z^ with x on its command, and its perturbation g^ of (29).
class ClosedLoopPerturbation {
 public:
  // The paper's controller (25)-(26) with theta* = level trim at `airspeed_mps`, on `model`.
  ClosedLoopPerturbation(const ScaledModel& model, const FeedbackGains& gains,
                         std::shared_ptr<const Command> command, double airspeed_mps);

  // F(z^, t) = (e_z', z'' - z_c'', theta', theta'') of the plant state
  // (x_c, x_c', z_c + e_z, z_c' + e_z', theta* + theta~, theta') under the controller's controls.
  // Throws TransformError (with t and z^) where the transform has no physical controls.
  Eigen::Vector4d vector_field(double t, const Eigen::Vector4d& z_hat) const;
  // g^(0, 0, z^, Y_c(t)) = F(z^, t) - A_c z^.
  Eigen::Vector4d perturbation(double t, const Eigen::Vector4d& z_hat) const;
  // d g^ / d z^ by central differences with step h.
  Eigen::Matrix4d jacobian(double t, const Eigen::Vector4d& z_hat, double h = 1e-6) const;

  const NominalSystem& nominal() const { return nominal_; }
  const Eigen::Matrix4d& closed_loop_matrix() const { return A_c_; }
  double theta_star() const { return nominal_.trim.theta; }
  const Command& command() const { return controller_.command(); }
  const ScaledModel& model() const { return model_; }

 private:
  ScaledModel model_;
  NominalSystem nominal_;
  Eigen::Matrix4d A_c_;
  TrackingController controller_;
};

struct TheoremOptions {
  // Radius of the ball ||z^|| < r (scaled units). NaN (the default): chosen by choose_radius, the
  // r that maximises the delta allowance lmin alpha r / lmax for level flight (k = gamma_level(r),
  // rho = 1). gamma_level grows with r (about 12 r for the DC-8) while alpha must stay positive
  // (k_max is about 2e-5), so a larger r breaks k < k_max and a smaller one shrinks the
  // allowance: for small manoeuvres (rho near 1) no other r lets the theorem cover more. A fixed
  // r such as 0.05 (0.5 m, 0.5 m/s, 2.9 deg, 2.9 deg/s along the axes) is the physically natural
  // ball, but there the DC-8 fails k < k_max by 4 orders of magnitude; the scan reports a few.
  double r = std::numeric_limits<double>::quiet_NaN();
  double time_step_s = 0.1;  // grid on [0, T]
  // T: the command is level from T on. NaN: the command's last breakpoint (0 if none).
  double horizon_s = std::numeric_limits<double>::quiet_NaN();
  double level_probe_after_s = 1.0;  // gamma_level is evaluated at T + this
  int random_directions = 32;
  std::uint32_t seed = 20240909;
  std::vector<double> radii_fraction = {0.01, 0.1, 0.25, 0.5, 0.75, 1.0};
  bool worst_linear_direction = true;    // add +-the top right singular vector of J(0, t)
  bool jacobian_cross_check = true;      // the Jacobian norm at every sample point
  double jacobian_step_fraction = 0.01;  // central-difference step h = this * r
  std::vector<double> scan_radii = {0.01, 0.05, 0.2};  // summarised in the report
};

// gamma(t), delta(t) on the grid, and their constant values for t > T, at options.r (which must
// be given here).
struct PerturbationSeries {
  std::vector<double> t, gamma, delta, gamma_jacobian;  // gamma_jacobian empty without the check
  double gamma_level = 0.0;
  double gamma_jacobian_level = std::numeric_limits<double>::quiet_NaN();
  double delta_level = 0.0;
  int points_per_time = 0;  // sample points of z^ at each instant (besides z^ = 0)
};
PerturbationSeries perturbation_series(const ClosedLoopPerturbation& loop,
                                       const TheoremOptions& options);

// gamma on a grid that ends at T, and its value for all t > T.
struct GammaProfile {
  std::vector<double> t, gamma;
  double gamma_level = 0.0;
};

// Assumption 2 for one k: c, alpha, rho, and the delta condition.
struct Assumption2Check {
  double k = 0.0;
  double c = 0.0;            // max over s <= t of int_s^t (gamma - k), what the lemma needs
  double c_from_zero = 0.0;  // max over t of int_0^t (gamma - k), the printed form
  double alpha = 0.0;
  double log_rho = 0.0;  // ln rho = lmax c / lmin (rho itself overflows easily)
  double sup_delta = 0.0;
  double log_delta_admissible = 0.0;  // ln(lmin alpha r / (lmax rho)), -inf when alpha <= 0
  double log10_delta_excess = 0.0;    // log10(sup delta / admissible) = log10(b / r)
  bool holds = false;
  std::string failed_condition;          // empty when it holds
  std::optional<double> ultimate_bound;  // b (scaled) when it holds
};
Assumption2Check check_assumption2(const LyapunovBounds& bounds, const GammaProfile& gamma,
                                   double sup_delta, double k, double r);
// The k in [gamma_level, k_max) that maximises alpha / rho, i.e. the admissible delta and
// 1 / b at once (ln alpha - (lmax/lmin) c(k) is concave in k): Assumption 2 asks for *some* k.
Assumption2Check best_assumption2(const LyapunovBounds& bounds, const GammaProfile& gamma,
                                  double sup_delta, double r);

// The r described at TheoremOptions::r: a log grid on [1e-9, 1] (5 per decade), refined by golden
// section in ln r. Needs only the level tail of the command.
double choose_radius(const ClosedLoopPerturbation& loop, const LyapunovBounds& bounds,
                     const TheoremOptions& options);

struct RadiusSummary {
  double r = 0.0;
  double gamma_level = 0.0;
  double max_gamma = 0.0;
  Assumption2Check best;
};

struct TheoremReport {
  double airspeed_mps = 0.0, g = 0.0, r = 0.0, horizon_s = 0.0;
  bool r_chosen = false;  // r from choose_radius (options.r was NaN)
  PitchLoopCertificate certificate;
  bool assumption1 = false;
  PerturbationSeries series;  // empty when Assumption 1 fails
  double sup_delta = 0.0, time_of_sup_delta_s = 0.0, max_gamma = 0.0, time_of_max_gamma_s = 0.0;
  double max_gamma_jacobian = std::numeric_limits<double>::quiet_NaN();
  Assumption2Check long_run_k;  // k = gamma_level, the smallest k the level tail allows
  Assumption2Check best_k;      // k chosen by best_assumption2
  std::optional<Assumption2Check> lipschitz_best_k;  // the same with the Jacobian-norm gamma
  bool assumption2 = false;                          // best_k.holds
  std::string failed_condition;                      // empty when both assumptions hold
  std::optional<double> ultimate_bound_scaled;
  std::optional<double> ultimate_bound_m;  // on |e_z|: b g
  std::vector<RadiusSummary> radius_scan;
};

// Assumption 1 for `gains` on nominal_system(model, airspeed), then (if it holds) Assumption 2
// and the bound along `command` with x on its command. Throws InputError for bad options or a
// command that is not level after T, DesignError, TransformError (with t and z^).
TheoremReport evaluate_theorem(const ScaledModel& model, const FeedbackGains& gains,
                               std::shared_ptr<const Command> command, double airspeed_mps,
                               const LqrWeights& weights, const TheoremOptions& options);

// The largest NOE height H (the other parameters from `base`) for which Assumption 2 holds with
// these gains and r (chosen once, up front, when options.r is NaN), by bisection on ln H in
// [1e-15 base.height_m, base.height_m] (upwards by doubling, up to 1e4 base.height_m, when it
// holds at base); H = 0 (level flight) is checked first. Assumes the verdict changes once.
struct HeightSearch {
  std::optional<double> height_m;       // none when it fails even at the lower end
  std::optional<TheoremReport> report;  // the full report at that height
  double lower_m = 0.0, upper_m = 0.0;  // the last bracket: holds at lower, fails at upper
  int evaluations = 0;
  std::string note;
};
HeightSearch largest_height_satisfying_assumption2(const ScaledModel& model,
                                                   const FeedbackGains& gains,
                                                   const NoeParameters& base, double airspeed_mps,
                                                   const LqrWeights& weights,
                                                   const TheoremOptions& options,
                                                   double relative_tolerance = 1e-4);

nlohmann::json to_json(const PitchLoopCertificate& certificate);
nlohmann::json to_json(const Assumption2Check& check);
nlohmann::json to_json(const TheoremReport& report);  // without the series
nlohmann::json to_json(const HeightSearch& search);

}  // namespace ctol
