#include "ctol/analysis/robust_stability.hpp"

#include "ctol/results/results_io.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>
#include <tuple>
#include <utility>

#include <fmt/format.h>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/care.hpp"
#include "ctol/linalg/eigenvalues.hpp"

namespace ctol {
namespace {

using Eigen::Index;
using Eigen::MatrixXd;
using Eigen::Vector4d;

// C of the Lyapunov equation must be symmetric to this relative accuracy.
constexpr double kLyapunovSymmetryTol = 1e-12;
// Gains within this relative distance of the LQR gains are taken as the LQR gains.
constexpr double kLqrMatchTol = 1e-9;
// Golden-section steps for the best k: 0.618^100 of the bracket is below rounding.
constexpr int kGoldenSteps = 100;

std::string vector_str(const Vector4d& v) {
  return fmt::format("({:.6g}, {:.6g}, {:.6g}, {:.6g})", v[0], v[1], v[2], v[3]);
}

// 2-norm of a 4x4 matrix (its largest singular value).
double spectral_norm(const Eigen::Matrix4d& J) {
  return Eigen::JacobiSVD<Eigen::Matrix4d>(J).singularValues()(0);
}

Eigen::Vector4cd sorted_eigenvalues(const Eigen::Matrix4d& M) {
  Eigen::Vector4cd ev = eigenvalues(M).values;
  std::sort(ev.data(), ev.data() + 4,
            [](const std::complex<double>& a, const std::complex<double>& b) {
              return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
            });
  return ev;
}

// Fixed sample directions on the unit sphere of R^4: the axes, the pairwise +-sums of axes, and
// `random_count` directions from a fixed seed. Normal deviates by Box-Muller on mt19937's raw
// output, which the standard fixes bit for bit (std::normal_distribution is not portable).
std::vector<Vector4d> fixed_directions(int random_count, std::uint32_t seed) {
  std::vector<Vector4d> directions;
  for (int i = 0; i < 4; ++i) {
    for (double sign : {1.0, -1.0}) directions.push_back(sign * Vector4d::Unit(i));
  }
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      for (double si : {1.0, -1.0}) {
        for (double sj : {1.0, -1.0}) {
          directions.push_back((si * Vector4d::Unit(i) + sj * Vector4d::Unit(j)) / std::sqrt(2.0));
        }
      }
    }
  }
  std::mt19937 generator(seed);
  auto uniform = [&generator] { return (static_cast<double>(generator()) + 0.5) / 4294967296.0; };
  auto normal = [&uniform] {
    return std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * std::numbers::pi * uniform());
  };
  for (int n = 0; n < random_count; ++n) {
    Vector4d d(normal(), normal(), normal(), normal());
    directions.push_back(d.normalized());
  }
  return directions;
}

// `r_given`: r must be set (the series); otherwise NaN asks for choose_radius.
void validate(const TheoremOptions& o, bool r_given) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw InputError("theorem options: " + what);
  };
  require((!r_given && std::isnan(o.r)) || (o.r > 0.0 && std::isfinite(o.r)),
          fmt::format("r = {} must be positive{}", o.r, r_given ? "" : " (or NaN: chosen)"));
  require(o.time_step_s > 0.0 && std::isfinite(o.time_step_s),
          fmt::format("time_step_s = {} must be positive", o.time_step_s));
  require(std::isnan(o.horizon_s) || (o.horizon_s >= 0.0 && std::isfinite(o.horizon_s)),
          fmt::format("horizon_s = {} must be >= 0 (or NaN for the last breakpoint)", o.horizon_s));
  require(o.level_probe_after_s > 0.0 && std::isfinite(o.level_probe_after_s),
          fmt::format("level_probe_after_s = {} must be positive", o.level_probe_after_s));
  require(o.random_directions >= 0,
          fmt::format("random_directions = {} must be >= 0", o.random_directions));
  require(!o.radii_fraction.empty(), "radii_fraction is empty");
  for (double f : o.radii_fraction) {
    require(f > 0.0 && f <= 1.0, fmt::format("radius fraction {} must lie in (0, 1]", f));
  }
  require(
      o.jacobian_step_fraction > 0.0 && o.jacobian_step_fraction <= 0.1,
      fmt::format("jacobian_step_fraction = {} must lie in (0, 0.1]", o.jacobian_step_fraction));
  for (double r : o.scan_radii) {
    require(r > 0.0 && std::isfinite(r), fmt::format("scan radius {} must be positive", r));
  }
}

double horizon(const Command& command, const TheoremOptions& o) {
  if (!std::isnan(o.horizon_s)) return o.horizon_s;
  const std::vector<double> breaks = command.breakpoints();
  return breaks.empty() ? 0.0 : std::max(0.0, *std::max_element(breaks.begin(), breaks.end()));
}

// gamma_level stands for every t > T only if the command is level flight there.
void require_level(const Command& command, double t, double T) {
  const CommandPoint c = command.at(t);
  const double scale = 1e-12 * std::max(1.0, std::abs(c.x_dot));
  if (std::abs(c.z_dot) > scale || std::abs(c.z_ddot) > scale || std::abs(c.x_ddot) > scale) {
    throw InputError(fmt::format(
        "theorem: the command is not level after T = {} s (at t = {} s: z_c' = {} m/s, z_c'' = {} "
        "m/s^2, x_c'' = {} m/s^2); give horizon_s",
        T, t, c.z_dot, c.z_ddot, c.x_ddot));
  }
}

// gamma, delta and the Jacobian norm at one instant (see the header for the sampling).
struct InstantBounds {
  double gamma = 0.0, delta = 0.0, gamma_jacobian = std::numeric_limits<double>::quiet_NaN();
  int points = 0;
};

InstantBounds instant_bounds(const ClosedLoopPerturbation& loop, double t,
                             const std::vector<Vector4d>& fixed, const TheoremOptions& o) {
  InstantBounds b;
  const Vector4d zero = Vector4d::Zero();
  const Vector4d g0 = loop.perturbation(t, zero);
  b.delta = g0.norm();
  std::vector<Vector4d> directions = fixed;
  const double h = o.jacobian_step_fraction * o.r;
  if (o.worst_linear_direction || o.jacobian_cross_check) {
    const Eigen::Matrix4d J0 = loop.jacobian(t, zero, h);
    Eigen::JacobiSVD<Eigen::Matrix4d> svd(J0, Eigen::ComputeFullV);
    if (o.jacobian_cross_check) b.gamma_jacobian = svd.singularValues()(0);
    if (o.worst_linear_direction && svd.singularValues()(0) > 0.0) {
      directions.push_back(svd.matrixV().col(0));
      directions.push_back(-svd.matrixV().col(0));
    }
  }
  for (const Vector4d& d : directions) {
    for (double fraction : o.radii_fraction) {
      const Vector4d z = fraction * o.r * d;
      b.gamma = std::max(b.gamma, (loop.perturbation(t, z) - g0).norm() / z.norm());
      if (o.jacobian_cross_check) {
        b.gamma_jacobian = std::max(b.gamma_jacobian, spectral_norm(loop.jacobian(t, z, h)));
      }
      ++b.points;
    }
  }
  return b;
}

// int over the grid of (gamma - k) by trapezoids: the largest rise over any interval [s, t]
// (c of the lemma) and from 0 (the printed c). For k >= gamma_level nothing accrues after T.
std::pair<double, double> excess_integrals(const GammaProfile& p, double k) {
  double integral = 0.0, lowest = 0.0, c = 0.0, c_from_zero = 0.0;
  for (std::size_t i = 1; i < p.t.size(); ++i) {
    const double dt = p.t[i] - p.t[i - 1];
    integral += 0.5 * dt * (p.gamma[i - 1] + p.gamma[i]) - k * dt;
    lowest = std::min(lowest, integral);
    c = std::max(c, integral - lowest);
    c_from_zero = std::max(c_from_zero, integral);
  }
  return {c, c_from_zero};
}

// ln(alpha) - (lmax/lmin) c(k): ln of alpha/rho, which both the admissible delta and 1/b scale
// with.
double margin_objective(const LyapunovBounds& bounds, const GammaProfile& p, double k) {
  const double alpha = decay_rate_alpha(bounds, k);
  if (!(alpha > 0.0)) return -std::numeric_limits<double>::infinity();
  return std::log(alpha) - bounds.lambda_max_P / bounds.lambda_min_P * excess_integrals(p, k).first;
}

void summarise(TheoremReport& rep) {
  const PerturbationSeries& s = rep.series;
  rep.sup_delta = s.delta_level;
  rep.time_of_sup_delta_s = s.t.empty() ? 0.0 : s.t.back();
  rep.max_gamma = s.gamma_level;
  rep.time_of_max_gamma_s = rep.time_of_sup_delta_s;
  for (std::size_t i = 0; i < s.t.size(); ++i) {
    if (s.delta[i] > rep.sup_delta) {
      rep.sup_delta = s.delta[i];
      rep.time_of_sup_delta_s = s.t[i];
    }
    if (s.gamma[i] > rep.max_gamma) {
      rep.max_gamma = s.gamma[i];
      rep.time_of_max_gamma_s = s.t[i];
    }
  }
  if (!s.gamma_jacobian.empty()) {
    rep.max_gamma_jacobian =
        std::max(s.gamma_jacobian_level,
                 *std::max_element(s.gamma_jacobian.begin(), s.gamma_jacobian.end()));
  }
}

std::vector<RadiusSummary> radius_scan(const ClosedLoopPerturbation& loop,
                                       const LyapunovBounds& bounds, const TheoremOptions& o) {
  std::vector<RadiusSummary> scan;
  for (double r : o.scan_radii) {
    TheoremOptions scan_options = o;
    scan_options.r = r;
    scan_options.jacobian_cross_check = false;
    const PerturbationSeries s = perturbation_series(loop, scan_options);
    RadiusSummary row;
    row.r = r;
    row.gamma_level = s.gamma_level;
    row.max_gamma = std::max(s.gamma_level, *std::max_element(s.gamma.begin(), s.gamma.end()));
    const double sup_delta =
        std::max(s.delta_level, *std::max_element(s.delta.begin(), s.delta.end()));
    row.best = best_assumption2(bounds, {s.t, s.gamma, s.gamma_level}, sup_delta, r);
    scan.push_back(row);
  }
  return scan;
}

nlohmann::json matrix_json(const Eigen::Matrix4d& M) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({M(i, 0), M(i, 1), M(i, 2), M(i, 3)});
  return rows;
}

// NaN and infinities as null, as nlohmann does, but explicit for optionals.
nlohmann::json optional_json(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

// ---- Lyapunov equation ------------------------------------------------------------------------

LyapunovSolution solve_lyapunov(const Eigen::Ref<const MatrixXd>& A,
                                const Eigen::Ref<const MatrixXd>& C) {
  const Index n = A.rows();
  if (n == 0 || A.cols() != n || C.rows() != n || C.cols() != n) {
    throw InputError(fmt::format("Lyapunov: A is {}x{} and C is {}x{}; need equal square sizes",
                                 A.rows(), A.cols(), C.rows(), C.cols()));
  }
  if (!A.allFinite() || !C.allFinite()) {
    throw InputError("Lyapunov: A or C has a NaN or infinite entry");
  }
  if ((C - C.transpose()).norm() > kLyapunovSymmetryTol * C.norm()) {
    throw InputError("Lyapunov: C is not symmetric");
  }
  // Column-major vec: vec(A' X) = (I (x) A') vec X, vec(X A) = (A' (x) I) vec X, and block
  // (i, j) of A' (x) I is A(j, i) I.
  const Index m = n * n;
  MatrixXd M = MatrixXd::Zero(m, m);
  for (Index j = 0; j < n; ++j) M.block(j * n, j * n, n, n) += A.transpose();
  for (Index i = 0; i < n; ++i) {
    for (Index j = 0; j < n; ++j) M.block(i * n, j * n, n, n).diagonal().array() += A(j, i);
  }
  Eigen::FullPivLU<MatrixXd> lu(M);
  lu.setThreshold(1e-13);
  if (!lu.isInvertible()) {
    throw DesignError(fmt::format(
        "Lyapunov: singular ({}x{}): A has eigenvalues with lambda_i + lambda_j = 0", n, n));
  }
  const Eigen::VectorXd x = lu.solve(-Eigen::Map<const Eigen::VectorXd>(C.data(), m));
  const MatrixXd X0 = Eigen::Map<const MatrixXd>(x.data(), n, n);
  LyapunovSolution s;
  s.X = 0.5 * (X0 + X0.transpose());
  const MatrixXd AtX = A.transpose() * s.X;
  s.relative_residual = (AtX + AtX.transpose() + C).norm() / (2.0 * AtX.norm() + C.norm());
  if (!(s.relative_residual <= kLyapunovMaxRelativeResidual)) {
    throw DesignError(fmt::format("Lyapunov: relative residual {:.3g} above {:.0e} ({}x{})",
                                  s.relative_residual, kLyapunovMaxRelativeResidual, n, n));
  }
  return s;
}

// ---- Assumption 1 and the Lyapunov function ------------------------------------------------

double admissible_k_max(const LyapunovBounds& b) {
  return b.lambda_min_P * b.lambda_min_Q_hat / (2.0 * b.lambda_max_P * b.lambda_max_P);
}

double decay_rate_alpha(const LyapunovBounds& b, double k) {
  return 0.5 * (b.lambda_min_Q_hat / b.lambda_max_P - 2.0 * k * b.lambda_max_P / b.lambda_min_P);
}

double ultimate_bound(const LyapunovBounds& b, double alpha, double log_rho, double sup_delta) {
  return std::exp(log_rho) * b.lambda_max_P * sup_delta / (alpha * b.lambda_min_P);
}

PitchLoopCertificate pitch_loop_certificate(const NominalSystem& nominal, const Vector4d& k,
                                            const LqrWeights& weights) {
  PitchLoopCertificate c;
  const Eigen::RowVector4d K = k.transpose();
  c.A_c = nominal.A - nominal.B * K;
  c.eigenvalues = sorted_eigenvalues(c.A_c);
  c.hurwitz = (c.eigenvalues.real().array() < 0.0).all();
  const LqrDesign lqr = design_pitch_loop(nominal, weights);
  const Vector4d k_lqr = lqr.K.row(0).transpose();
  c.lqr_gains = (k - k_lqr).norm() <= kLqrMatchTol * k_lqr.norm();
  if (!c.hurwitz) {
    c.P_source = "none";
    return c;
  }
  if (c.lqr_gains) {  // eq (27): A_c' P + P A_c = -(Q + P B R^-1 B' P)
    c.P = lqr.P;
    c.Q_hat = weights.Q + c.P * nominal.B * nominal.B.transpose() * c.P / weights.R;
    c.P_source = "care";
  } else {  // the Lyapunov generalisation: Q^ = Q + K' R K
    c.Q_hat = weights.Q + K.transpose() * weights.R * K;
    c.P = solve_lyapunov(c.A_c, c.Q_hat).X;
    c.P_source = "lyapunov";
  }
  const Eigen::Matrix4d AtP = c.A_c.transpose() * c.P;
  c.relative_residual =
      (AtP + AtP.transpose() + c.Q_hat).norm() / (2.0 * AtP.norm() + c.Q_hat.norm());
  const Vector4d p = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(c.P).eigenvalues();
  const Vector4d q = Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d>(c.Q_hat).eigenvalues();
  if (!(p[0] > 0.0)) {
    throw DesignError(fmt::format("theorem: P ({}) is not positive definite (lambda_min = {:.3g})",
                                  c.P_source, p[0]));
  }
  c.bounds = {p[0], p[3], q[0]};
  c.k_max = admissible_k_max(c.bounds);
  return c;
}

// ---- The exact closed loop and its perturbation --------------------------------------------

ClosedLoopPerturbation::ClosedLoopPerturbation(const ScaledModel& model, const FeedbackGains& gains,
                                               std::shared_ptr<const Command> command,
                                               double airspeed_mps)
    : model_(model),
      nominal_(nominal_system(model, airspeed_mps)),
      A_c_(nominal_.A - nominal_.B * gains.k.transpose()),
      controller_(model, std::move(command), gains,
                  std::make_shared<const ConstantPitchReference>(nominal_.trim.theta),
                  "feedback_only") {}

Vector4d ClosedLoopPerturbation::vector_field(double t, const Vector4d& z_hat) const {
  using namespace state_index;
  const CommandPoint c = scaled(controller_.command().at(t), model_.g);
  State s;
  s << c.x, c.x_dot, c.z + z_hat[0], c.z_dot + z_hat[1], theta_star() + z_hat[2], z_hat[3];
  try {
    const State ds = state_derivative(model_, s, controller_.output_for(t, s).controls);
    return {ds[z] - c.z_dot, ds[z_dot] - c.z_ddot, ds[theta], ds[theta_dot]};
  } catch (const TransformError& e) {
    throw TransformError(fmt::format("theorem: no physical controls at t = {} s, z^ = {}: {}", t,
                                     vector_str(z_hat), e.what()));
  }
}

Vector4d ClosedLoopPerturbation::perturbation(double t, const Vector4d& z_hat) const {
  return vector_field(t, z_hat) - A_c_ * z_hat;
}

Eigen::Matrix4d ClosedLoopPerturbation::jacobian(double t, const Vector4d& z_hat, double h) const {
  Eigen::Matrix4d J;
  for (int j = 0; j < 4; ++j) {
    const Vector4d step = h * Vector4d::Unit(j);
    J.col(j) = (perturbation(t, z_hat + step) - perturbation(t, z_hat - step)) / (2.0 * h);
  }
  return J;
}

PerturbationSeries perturbation_series(const ClosedLoopPerturbation& loop,
                                       const TheoremOptions& o) {
  validate(o, true);
  const double T = horizon(loop.command(), o);
  const double t_level = T + o.level_probe_after_s;
  require_level(loop.command(), t_level, T);
  const std::vector<Vector4d> directions = fixed_directions(o.random_directions, o.seed);
  const int steps = std::max(1, static_cast<int>(std::ceil(T / o.time_step_s - 1e-9)));
  PerturbationSeries s;
  for (int i = 0; i <= steps; ++i) {
    const double t = T * i / steps;  // uniform, ending exactly at T
    const InstantBounds b = instant_bounds(loop, t, directions, o);
    s.t.push_back(t);
    s.gamma.push_back(b.gamma);
    s.delta.push_back(b.delta);
    if (o.jacobian_cross_check) s.gamma_jacobian.push_back(b.gamma_jacobian);
    s.points_per_time = b.points;
  }
  const InstantBounds level = instant_bounds(loop, t_level, directions, o);
  s.gamma_level = level.gamma;
  s.gamma_jacobian_level = level.gamma_jacobian;
  s.delta_level = level.delta;
  return s;
}

double choose_radius(const ClosedLoopPerturbation& loop, const LyapunovBounds& bounds,
                     const TheoremOptions& options) {
  validate(options, false);
  const double t_level = horizon(loop.command(), options) + options.level_probe_after_s;
  require_level(loop.command(), t_level, t_level - options.level_probe_after_s);
  const std::vector<Vector4d> directions =
      fixed_directions(options.random_directions, options.seed);
  // ln(lmin alpha r / lmax) at k = gamma_level(r); -inf where alpha <= 0.
  auto allowance = [&](double log_r) {
    TheoremOptions o = options;
    o.r = std::exp(log_r);
    o.jacobian_cross_check = false;
    const double alpha =
        decay_rate_alpha(bounds, instant_bounds(loop, t_level, directions, o).gamma);
    if (!(alpha > 0.0)) return -std::numeric_limits<double>::infinity();
    return std::log(bounds.lambda_min_P * alpha * o.r / bounds.lambda_max_P);
  };
  const double lo = std::log(1e-9), step = std::log(10.0) / 5.0;
  double best = lo, best_value = allowance(lo);
  for (int i = 1; i <= 45; ++i) {
    const double value = allowance(lo + i * step);
    if (value > best_value) {
      best = lo + i * step;
      best_value = value;
    }
  }
  if (!std::isfinite(best_value)) return std::exp(lo);  // no r works; the report says why
  // Golden section between the neighbours of the best grid point.
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = best - step, b = best + step;
  double x1 = b - phi * (b - a), x2 = a + phi * (b - a);
  double f1 = allowance(x1), f2 = allowance(x2);
  for (int i = 0; i < 40; ++i) {
    if (f1 >= f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - phi * (b - a), f1 = allowance(x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + phi * (b - a), f2 = allowance(x2);
    }
  }
  return std::max(f1, f2) > best_value ? std::exp(f1 >= f2 ? x1 : x2) : std::exp(best);
}

// ---- Assumption 2 and the bound ---------------------------------------------------------------

Assumption2Check check_assumption2(const LyapunovBounds& bounds, const GammaProfile& p,
                                   double sup_delta, double k, double r) {
  Assumption2Check a;
  a.k = k;
  a.sup_delta = sup_delta;
  const double k_max = admissible_k_max(bounds);
  if (k < p.gamma_level) {
    a.c = a.c_from_zero = a.log_rho = std::numeric_limits<double>::infinity();
    a.failed_condition = fmt::format(
        "int_0^t gamma <= k t + c: k = {:.6g} is below gamma_level = {:.6g}, so no finite c", k,
        p.gamma_level);
    return a;
  }
  std::tie(a.c, a.c_from_zero) = excess_integrals(p, k);
  a.alpha = decay_rate_alpha(bounds, k);
  a.log_rho = bounds.lambda_max_P / bounds.lambda_min_P * a.c;
  if (!(k < k_max)) {
    a.log_delta_admissible = -std::numeric_limits<double>::infinity();
    a.log10_delta_excess = std::numeric_limits<double>::infinity();
    a.failed_condition = fmt::format(
        "k < k_max: k = {:.6g} >= k_max = {:.6g} ({:.4g} times k_max), so alpha = {:.6g} <= 0", k,
        k_max, k / k_max, a.alpha);
    return a;
  }
  a.log_delta_admissible =
      std::log(bounds.lambda_min_P * a.alpha * r / bounds.lambda_max_P) - a.log_rho;
  a.log10_delta_excess = (std::log(sup_delta) - a.log_delta_admissible) / std::numbers::ln10;
  a.holds = sup_delta == 0.0 || std::log(sup_delta) < a.log_delta_admissible;
  if (a.holds) {
    a.ultimate_bound = ultimate_bound(bounds, a.alpha, a.log_rho, sup_delta);
  } else {
    a.failed_condition = fmt::format(
        "sup delta < lmin alpha r / (lmax rho): sup delta = {:.6g} exceeds the admissible "
        "10^{:.6g} (r = {:.4g}, alpha = {:.6g}, ln rho = {:.6g}) by a factor 10^{:.4g}",
        sup_delta, a.log_delta_admissible / std::numbers::ln10, r, a.alpha, a.log_rho,
        a.log10_delta_excess);
  }
  return a;
}

Assumption2Check best_assumption2(const LyapunovBounds& bounds, const GammaProfile& p,
                                  double sup_delta, double r) {
  const double lo = p.gamma_level;
  const double hi = admissible_k_max(bounds);
  if (!(lo < hi)) return check_assumption2(bounds, p, sup_delta, lo, r);
  // Golden section on the concave objective over [lo, hi); hi itself gives alpha = 0.
  const double phi = 0.5 * (std::sqrt(5.0) - 1.0);
  double a = lo, b = hi;
  double x1 = b - phi * (b - a), x2 = a + phi * (b - a);
  double f1 = margin_objective(bounds, p, x1), f2 = margin_objective(bounds, p, x2);
  for (int i = 0; i < kGoldenSteps; ++i) {
    if (f1 >= f2) {
      b = x2, x2 = x1, f2 = f1;
      x1 = b - phi * (b - a), f1 = margin_objective(bounds, p, x1);
    } else {
      a = x1, x1 = x2, f1 = f2;
      x2 = a + phi * (b - a), f2 = margin_objective(bounds, p, x2);
    }
  }
  double k = f1 >= f2 ? x1 : x2;
  if (margin_objective(bounds, p, lo) >= std::max(f1, f2)) k = lo;  // optimum at the lower end
  return check_assumption2(bounds, p, sup_delta, k, r);
}

TheoremReport evaluate_theorem(const ScaledModel& model, const FeedbackGains& gains,
                               std::shared_ptr<const Command> command, double airspeed_mps,
                               const LqrWeights& weights, const TheoremOptions& options) {
  if (!command) throw InputError("theorem: no command given");
  validate(options, false);
  TheoremReport rep;
  rep.airspeed_mps = airspeed_mps;
  rep.g = model.g;
  rep.horizon_s = horizon(*command, options);
  const ClosedLoopPerturbation loop(model, gains, std::move(command), airspeed_mps);
  rep.certificate = pitch_loop_certificate(loop.nominal(), gains.k, weights);
  rep.assumption1 = rep.certificate.hurwitz;
  if (!rep.assumption1) {
    const std::complex<double> worst = rep.certificate.eigenvalues[3];
    rep.failed_condition = fmt::format(
        "Assumption 1: A_c is not Hurwitz (eigenvalue {:.6g}{:+.6g}i); the theorem says nothing",
        worst.real(), worst.imag());
    return rep;
  }
  TheoremOptions o = options;
  rep.r_chosen = std::isnan(options.r);
  if (rep.r_chosen) o.r = choose_radius(loop, rep.certificate.bounds, options);
  rep.r = o.r;
  rep.series = perturbation_series(loop, o);
  summarise(rep);
  const LyapunovBounds& bounds = rep.certificate.bounds;
  const GammaProfile profile{rep.series.t, rep.series.gamma, rep.series.gamma_level};
  rep.long_run_k = check_assumption2(bounds, profile, rep.sup_delta, profile.gamma_level, rep.r);
  rep.best_k = best_assumption2(bounds, profile, rep.sup_delta, rep.r);
  if (o.jacobian_cross_check) {
    rep.lipschitz_best_k = best_assumption2(
        bounds, {rep.series.t, rep.series.gamma_jacobian, rep.series.gamma_jacobian_level},
        rep.sup_delta, rep.r);
  }
  rep.assumption2 = rep.best_k.holds;
  if (rep.assumption2) {
    rep.ultimate_bound_scaled = rep.best_k.ultimate_bound;
    rep.ultimate_bound_m = *rep.best_k.ultimate_bound * model.g;
  } else {
    rep.failed_condition =
        "Assumption 2 fails for every admissible k: " + rep.best_k.failed_condition;
  }
  rep.radius_scan = radius_scan(loop, bounds, o);
  return rep;
}

namespace {

// r as evaluate_theorem would use it for this NOE family (choose_radius needs only the level tail,
// which does not depend on the height), so that every height is judged on the same ball.
double resolved_radius(const ScaledModel& model, const FeedbackGains& gains,
                       const NoeParameters& base, double airspeed_mps, const LqrWeights& weights,
                       const TheoremOptions& options) {
  if (!std::isnan(options.r)) return options.r;
  const ClosedLoopPerturbation loop(model, gains, std::make_shared<const NoeManeuver>(base),
                                    airspeed_mps);
  const PitchLoopCertificate c = pitch_loop_certificate(loop.nominal(), gains.k, weights);
  if (!c.hurwitz) return 1.0;  // any r: Assumption 1 fails first
  return choose_radius(loop, c.bounds, options);
}

}  // namespace

HeightSearch largest_height_satisfying_assumption2(const ScaledModel& model,
                                                   const FeedbackGains& gains,
                                                   const NoeParameters& base, double airspeed_mps,
                                                   const LqrWeights& weights,
                                                   const TheoremOptions& options,
                                                   double relative_tolerance) {
  if (!(base.height_m > 0.0) || !(relative_tolerance > 0.0 && relative_tolerance < 1.0)) {
    throw InputError(
        fmt::format("height search: need height_m > 0 and 0 < tolerance < 1 (got {}, {})",
                    base.height_m, relative_tolerance));
  }
  TheoremOptions quick = options;
  quick.r = resolved_radius(model, gains, base, airspeed_mps, weights, options);
  quick.jacobian_cross_check = false;
  quick.scan_radii.clear();
  HeightSearch search;
  std::string last_failure;
  auto holds = [&](double height) {
    NoeParameters p = base;
    p.height_m = height;
    ++search.evaluations;
    try {
      const TheoremReport rep = evaluate_theorem(
          model, gains, std::make_shared<const NoeManeuver>(p), airspeed_mps, weights, quick);
      last_failure = rep.failed_condition;
      return rep.assumption2;
    } catch (const TransformError& e) {  // g^ undefined somewhere in the ball: no Assumption 2
      last_failure = e.what();
      return false;
    }
  };
  search.lower_m = 1e-15 * base.height_m;
  search.upper_m = base.height_m;
  if (!holds(0.0)) {
    search.note = "fails even for level flight (H = 0): " + last_failure;
    return search;
  }
  if (!holds(search.lower_m)) {
    search.note =
        fmt::format("holds at H = 0 but not at H = {:.3g} m: {}", search.lower_m, last_failure);
    return search;
  }
  while (holds(search.upper_m)) {  // holds at the given height: look further up
    search.lower_m = search.upper_m;
    search.upper_m *= 2.0;
    if (search.upper_m > 1e4 * base.height_m) {
      search.note = "holds up to 1e4 times the given height; the search stopped there";
      break;
    }
  }
  while (search.upper_m / search.lower_m > 1.0 + relative_tolerance) {
    const double mid = std::sqrt(search.lower_m * search.upper_m);
    (holds(mid) ? search.lower_m : search.upper_m) = mid;
  }
  search.height_m = search.lower_m;
  NoeParameters p = base;
  p.height_m = search.lower_m;
  TheoremOptions final_options = options;
  final_options.r = quick.r;
  final_options.scan_radii.clear();
  search.report = evaluate_theorem(model, gains, std::make_shared<const NoeManeuver>(p),
                                   airspeed_mps, weights, final_options);
  return search;
}

// ---- JSON -----------------------------------------------------------------------------------

nlohmann::json to_json(const PitchLoopCertificate& c) {
  nlohmann::json eigenvalues = nlohmann::json::array();
  for (int i = 0; i < 4; ++i)
    eigenvalues.push_back({c.eigenvalues[i].real(), c.eigenvalues[i].imag()});
  return {{"A_c", matrix_json(c.A_c)},
          {"eigenvalues_re_im", eigenvalues},
          {"hurwitz", c.hurwitz},
          {"lqr_gains", c.lqr_gains},
          {"P_source", c.P_source},
          {"P", matrix_json(c.P)},
          {"Q_hat", matrix_json(c.Q_hat)},
          {"relative_residual", c.relative_residual},
          {"lambda_min_P", c.bounds.lambda_min_P},
          {"lambda_max_P", c.bounds.lambda_max_P},
          {"lambda_min_Q_hat", c.bounds.lambda_min_Q_hat},
          {"k_max", c.k_max}};
}

nlohmann::json to_json(const Assumption2Check& a) {
  return {{"k", a.k},
          {"c", a.c},
          {"c_from_zero", a.c_from_zero},
          {"alpha", a.alpha},
          {"ln_rho", a.log_rho},
          {"sup_delta", a.sup_delta},
          {"log10_delta_admissible", number_or_null(a.log_delta_admissible / std::numbers::ln10)},
          {"log10_delta_excess", number_or_null(a.log10_delta_excess)},
          {"holds", a.holds},
          {"failed_condition", a.failed_condition},
          {"ultimate_bound_scaled", optional_json(a.ultimate_bound)}};
}

nlohmann::json to_json(const TheoremReport& rep) {
  nlohmann::json scan = nlohmann::json::array();
  for (const RadiusSummary& row : rep.radius_scan) {
    scan.push_back({{"r", row.r},
                    {"gamma_level", row.gamma_level},
                    {"max_gamma", row.max_gamma},
                    {"best_k", to_json(row.best)}});
  }
  return {{"airspeed_mps", rep.airspeed_mps},
          {"r", rep.r},
          {"r_chosen", rep.r_chosen},
          {"horizon_s", rep.horizon_s},
          {"assumption1", rep.assumption1},
          {"assumption2", rep.assumption2},
          {"failed_condition", rep.failed_condition},
          {"certificate", to_json(rep.certificate)},
          {"sup_delta", rep.sup_delta},
          {"time_of_sup_delta_s", rep.time_of_sup_delta_s},
          {"max_gamma", rep.max_gamma},
          {"time_of_max_gamma_s", rep.time_of_max_gamma_s},
          {"gamma_level", rep.series.gamma_level},
          {"max_gamma_jacobian", rep.max_gamma_jacobian},
          {"gamma_jacobian_level", rep.series.gamma_jacobian_level},
          {"sample_points_per_time", rep.series.points_per_time},
          {"time_points", rep.series.t.size()},
          {"long_run_k", to_json(rep.long_run_k)},
          {"best_k", to_json(rep.best_k)},
          {"lipschitz_best_k",
           rep.lipschitz_best_k ? to_json(*rep.lipschitz_best_k) : nlohmann::json(nullptr)},
          {"ultimate_bound_scaled", optional_json(rep.ultimate_bound_scaled)},
          {"ultimate_bound_m", optional_json(rep.ultimate_bound_m)},
          {"radius_scan", scan}};
}

nlohmann::json to_json(const HeightSearch& s) {
  return {{"height_m", optional_json(s.height_m)},
          {"bracket_m", {s.lower_m, s.upper_m}},
          {"evaluations", s.evaluations},
          {"note", s.note},
          {"report", s.report ? to_json(*s.report) : nlohmann::json(nullptr)}};
}

}  // namespace ctol
