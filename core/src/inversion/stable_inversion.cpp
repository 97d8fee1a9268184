#include "ctol/inversion/stable_inversion.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "ctol/foundation/errors.hpp"
#include "ctol/model/control_transform.hpp"
#include "ctol/model/normal_form.hpp"
#include "picard_on_grid.hpp"
#include "scratch_buffers.hpp"

namespace ctol {

// ---- eqs (41)-(42) -----------------------------------------------------------------------------

Controls exact_tracking_controls(const ScaledModel& model, const CommandPoint& command,
                                 double theta, double theta_dot) {
  const CommandPoint c = scaled(command, model.g);
  State s;
  s << c.x, c.x_dot, c.z, c.z_dot, theta, theta_dot;
  return transform_controls(model, s, {c.x_ddot, c.z_ddot});
}

double internal_dynamics(const ScaledModel& model, const CommandPoint& command, double theta,
                         double theta_dot) {
  return exact_tracking_controls(model, command, theta, theta_dot).u_m;
}

void SaddleDynamics::set_linearisation(double trim_theta, double a43, double a44) {
  const double discriminant = a44 * a44 + 4.0 * a43;
  if (!(a43 > 0.0) || !(discriminant > 0.0)) {
    throw InversionError(
        fmt::format("stable inversion: the zero dynamics are not a saddle (a43 = {}, a44 = {})",
                    a43, a44),
        InversionFailure::not_saddle);
  }
  const double root = std::sqrt(discriminant);
  const double stable = 0.5 * (a44 - root), unstable = 0.5 * (a44 + root);
  if (!(stable < 0.0) || !(unstable > 0.0)) {  // a43 too small against a44 for the rounding
    throw InversionError(
        fmt::format("stable inversion: the zero dynamics are not a saddle to double precision "
                    "(a43 = {}, a44 = {}: eigenvalues {} and {})",
                    a43, a44, stable, unstable),
        InversionFailure::not_saddle);
  }
  trim_theta_ = trim_theta;
  a43_ = a43;
  a44_ = a44;
  stable_ = stable;
  unstable_ = unstable;
}

InternalDynamics::InternalDynamics(const ScaledModel& model, std::shared_ptr<const Command> command,
                                   double reference_speed_mps)
    : model_(model), command_(std::move(command)) {
  if (!command_) throw InputError("stable inversion: no command given");
  // One trim serves both ends of the horizon: the speed before and after the manoeuvre must be
  // the reference speed (a speed step would need a second saddle at t -> +inf).
  const std::vector<double> breaks = command_->breakpoints();
  const double before = breaks.empty() ? -1.0 : breaks.front() - 1.0;
  const double after = breaks.empty() ? 1.0 : breaks.back() + 1.0;
  for (double t : {before, after}) {
    const CommandPoint c = command_->at(t);
    if (std::abs(c.x_dot - reference_speed_mps) > 1e-9 * reference_speed_mps || c.z_dot != 0.0 ||
        c.x_ddot != 0.0 || c.z_ddot != 0.0) {
      throw InversionError(
          fmt::format(
              "stable inversion: the command must be level flight at {} m/s before and after the "
              "manoeuvre (at t = {} s it has X_c' = {} m/s, Z_c' = {} m/s)",
              reference_speed_mps, t, c.x_dot, c.z_dot),
          InversionFailure::command_not_level);
    }
  }
  const NominalSystem nominal = nominal_system(model, reference_speed_mps);
  set_linearisation(nominal.trim.theta, nominal.A(3, 2), nominal.A(3, 3));
}

double InternalDynamics::operator()(double theta, double theta_dot, double t, int side) const {
  const double at = side < 0 ? std::nextafter(t, -std::numeric_limits<double>::infinity()) : t;
  try {
    return internal_dynamics(model_, command_->at(at), theta, theta_dot);
  } catch (const TransformError& e) {
    throw InversionError(fmt::format("internal dynamics at t = {:.6f} s, theta = {:.6g} rad, "
                                     "theta' = {:.6g} rad/s: {}",
                                     t, theta, theta_dot, e.what()),
                         InversionFailure::outside_domain);
  }
}

LinearSaddle::LinearSaddle(double trim_theta, double a43, double a44,
                           std::function<double(double)> forcing, std::vector<double> breakpoints)
    : forcing_(std::move(forcing)), breakpoints_(std::move(breakpoints)) {
  set_linearisation(trim_theta, a43, a44);
}

double LinearSaddle::operator()(double theta, double theta_dot, double t, int side) const {
  const double at = side < 0 ? std::nextafter(t, -std::numeric_limits<double>::infinity()) : t;
  return a43() * (theta - trim_theta()) + a44() * theta_dot + forcing_(at);
}

// ---- F at fixed points ------------------------------------------------------------------------

void SaddleDynamics::PointEvaluation::operator()(const std::vector<double>& theta,
                                                 const std::vector<double>& theta_dot,
                                                 std::vector<double>& out) {
  if (theta.size() != size_ || theta_dot.size() != size_) {
    throw InputError(fmt::format("point evaluation: {} points, given {} theta and {} theta'", size_,
                                 theta.size(), theta_dot.size()));
  }
  out.resize(size_);
  evaluate(theta, theta_dot, out);
}

namespace {

double left_limit_time(double t, int side) {
  return side < 0 ? std::nextafter(t, -std::numeric_limits<double>::infinity()) : t;
}

class PointwiseEvaluation final : public SaddleDynamics::PointEvaluation {
 public:
  PointwiseEvaluation(const SaddleDynamics& dynamics, std::vector<double> t, std::vector<int> side)
      : PointEvaluation(t.size()), dynamics_(dynamics), t_(std::move(t)), side_(std::move(side)) {}
  void evaluate_range(std::size_t first, std::span<const double> theta,
                      std::span<const double> theta_dot, std::span<double> out) override {
    for (std::size_t j = 0; j < theta.size(); ++j)
      out[j] = dynamics_(theta[j], theta_dot[j], t_[first + j], side_[first + j]);
  }

 private:
  const SaddleDynamics& dynamics_;
  ScratchVector<double> t_;
  ScratchVector<int> side_;
};

// The printed quadratic (14) (slip quadratic_14): the command and its flight path per point,
// the whole transform per call.
class PrintedQuadraticEvaluation final : public SaddleDynamics::PointEvaluation {
 public:
  PrintedQuadraticEvaluation(const InternalDynamics& dynamics, std::vector<double> t,
                             std::vector<int> side)
      : PointEvaluation(t.size()), dynamics_(dynamics), t_(std::move(t)), side_(std::move(side)) {
    const ScaledModel& model = dynamics.model();
    points_.resize(t_.size());
    for (std::size_t i = 0; i < t_.size(); ++i) {
      const CommandPoint c =
          scaled(dynamics.command().at(left_limit_time(t_[i], side_[i])), model.g);
      State s;
      s << c.x, c.x_dot, c.z, c.z_dot, 0.0, 0.0;
      Point& p = points_[i];
      p.demand = {c.x_ddot, c.z_ddot};
      try {
        p.path = flight_path(s);
        p.valid = true;
      } catch (const TransformError&) {
        p.valid = false;  // evaluate() reports it, with the time
      }
    }
  }

  void evaluate_range(std::size_t first, std::span<const double> theta,
                      std::span<const double> theta_dot, std::span<double> out) override {
    const ScaledModel& model = dynamics_.model();
    for (std::size_t j = 0; j < theta.size(); ++j) {
      const std::size_t i = first + j;
      const Point& point = points_[i];
      if (point.valid) {
        FlightPath path = point.path;
        path.alpha = theta[j] - path.gamma;
        path.sin_theta = std::sin(theta[j]);
        path.cos_theta = std::cos(theta[j]);
        set_angle_of_attack_terms(path);
        try {
          out[j] = transform_controls(model, path, theta_dot[j], point.demand).u_m;
          continue;
        } catch (const TransformError&) {
        }
      }
      // The full evaluation throws the InversionError with the state and the reason.
      out[j] = dynamics_(theta[j], theta_dot[j], t_[i], side_[i]);
    }
  }

 private:
  struct Point {
    Demand demand;
    FlightPath path;
    bool valid = false;
  };
  const InternalDynamics& dynamics_;
  ScratchVector<double> t_;
  ScratchVector<int> side_;
  std::vector<Point> points_;
};

// Along the command the state is (x_c, x_c', z_c, z_c', theta, theta'): speed and flight-path
// angle depend on t alone, and so do N, T, k = K3/v^2 and the constant C of the quadratic (14)
// and the speed terms of the lift (9). Each term below is the expression of thrust_quadratic,
// physical_thrust_root, lift_without_controls and transform_controls (control_transform.hpp,
// dynamics.hpp) with its operands in the same order, so every rounding is the same and the
// values are those of InternalDynamics::operator() bit for bit.
// It is a copy because the model's transform takes one point per call, rebuilding the terms that
// depend on t alone, and may throw at each point: its calls keep the compiler from running the
// points side by side. Through transform_controls at flight paths prepared per point (as
// PrintedQuadraticEvaluation does), the inversion of BM_StableInversionNoe takes twice as long.
// tests/test_stable_inversion.cpp compares the copy with transform_controls on thousands of
// states for each of its code paths, bit for bit: a change of one operand's order shows there.
class CommandPathEvaluation final : public SaddleDynamics::PointEvaluation {
 public:
  CommandPathEvaluation(const InternalDynamics& dynamics, std::vector<double> t,
                        std::vector<int> side)
      : PointEvaluation(t.size()),
        dynamics_(dynamics),
        t_(std::move(t)),
        side_(std::move(side)),
        gamma_(ScratchVector<double>::with_capacity(size())),
        sin_gamma_(ScratchVector<double>::with_capacity(size())),
        cos_gamma_(ScratchVector<double>::with_capacity(size())),
        v_(ScratchVector<double>::with_capacity(size())),
        k_(ScratchVector<double>::with_capacity(size())),
        normal_(ScratchVector<double>::with_capacity(size())),
        C_(ScratchVector<double>::with_capacity(size())),
        lift_gamma_(ScratchVector<double>::with_capacity(size())) {
    const double r = 1.0 / dynamics.model().g;
    FlightPath path;  // of the point before: level flight repeats it node after node
    double x_dot = std::numeric_limits<double>::quiet_NaN(), z_dot = x_dot;
    for (std::size_t i = 0; i < size(); ++i) {
      // scaled() of the four rates the transform uses.
      const CommandPoint c = dynamics.command().at(left_limit_time(t_[i], side_[i]));
      if (!same_bits(c.x_dot * r, x_dot) || !same_bits(c.z_dot * r, z_dot)) {
        x_dot = c.x_dot * r;
        z_dot = c.z_dot * r;
        path = speed_and_path_angle(x_dot, z_dot);
      }
      add_point(path, {c.x_ddot * r, c.z_ddot * r});
    }
  }

  void evaluate_range(std::size_t first, std::span<const double> theta,
                      std::span<const double> theta_dot, std::span<double> out) override {
    const bool derived = !dynamics_.model().slips.any();
    const std::size_t stop = first + theta.size();  // the caller's arrays hold point i at i - first
    for (std::size_t begin = first; begin < stop; begin += Block::size) {
      const std::size_t end = std::min(stop, begin + Block::size);
      for (std::size_t i = begin; i < end; ++i) {  // the calls, in a loop of their own
        const double pitch = theta[i - first];     // one load: the stores below might alias theta
        block_.sine[i - begin] = std::sin(pitch);
        block_.cosine[i - begin] = std::cos(pitch);
      }
      angle_of_attack_terms(begin, end);
      const bool solvable = quadratic(begin, end);
      if (derived) {
        controls<true>(begin, end, first, theta, theta_dot, out);
      } else {
        controls<false>(begin, end, first, theta, theta_dot, out);
      }
      if (!solvable) {
        // A point where the transform has no solution: the full evaluation throws the
        // InversionError with the state and the reason.
        for (std::size_t i = begin; i < end; ++i) {
          if (!block_.solvable(i - begin))
            out[i - first] = full_evaluation(i, theta[i - first], theta_dot[i - first]);
        }
      }
    }
  }

 private:
  // The quantities of the points [begin, end) of one pass, in loops without calls or branches
  // (which the compiler may run on several points at once, each with the same operations).
  struct Block {
    static constexpr std::size_t size = 256;
    std::array<double, size> sine, cosine, beta, discriminant, root, denominator;
    bool solvable(std::size_t j) const { return discriminant[j] >= 0.0 && denominator[j] != 0.0; }
  };

  // sin alpha and cos alpha at [begin, end) from theta's in block_, as set_angle_of_attack_terms
  // computes them.
  void angle_of_attack_terms(std::size_t begin, std::size_t end) {
    const double *sin_gamma = sin_gamma_.data(), *cos_gamma = cos_gamma_.data();
    Block& b = block_;
    for (std::size_t j = 0; j < end - begin; ++j) {
      const std::size_t i = begin + j;
      const double sin_theta = b.sine[j], cos_theta = b.cosine[j];
      b.sine[j] = sin_theta * cos_gamma[i] - cos_theta * sin_gamma[i];
      b.cosine[j] = cos_theta * cos_gamma[i] + sin_theta * sin_gamma[i];
    }
  }

  // thrust_quadratic and the root of physical_thrust_root at [begin, end); false if the
  // quadratic has no real root at some point (its discriminant is negative) or is degenerate.
  bool quadratic(std::size_t begin, std::size_t end) {
    const double *k = k_.data(), *normal = normal_.data(), *C = C_.data();
    Block& b = block_;
    const std::size_t n = end - begin;
    for (std::size_t j = 0; j < n; ++j) {
      const std::size_t i = begin + j;
      const double a = k[i] * b.sine[j] * b.sine[j];
      b.beta[j] = b.cosine[j] + 2.0 * k[i] * normal[i] * b.sine[j];
      b.discriminant[j] = b.beta[j] * b.beta[j] - 4.0 * a * C[i];
    }
    square_roots(b.discriminant.data(), b.root.data(), n);
    int unsolvable = 0;
    for (std::size_t j = 0; j < n; ++j) {
      b.denominator[j] = b.beta[j] + std::copysign(b.root[j], b.beta[j]);
      unsolvable += !(b.discriminant[j] >= 0.0) | (b.denominator[j] == 0.0);
    }
    return unsolvable == 0;
  }

  // root = sqrt(value), correctly rounded like std::sqrt; two at a time where SSE2 is there (the
  // compiler does not vectorise std::sqrt, which may set errno). A negative value gives NaN,
  // and the point is not solvable.
  static void square_roots(const double* value, double* root, std::size_t n) {
    std::size_t j = 0;
#if defined(__SSE2__)
    for (; j + 2 <= n; j += 2) _mm_storeu_pd(root + j, _mm_sqrt_pd(_mm_loadu_pd(value + j)));
#endif
    for (; j < n; ++j) root[j] = value[j] >= 0.0 ? std::sqrt(value[j]) : std::nan("");
  }

  // u_m at the points [begin, end) from block_ (meaningless where the point is not solvable),
  // into out[i - first] from theta[i - first], theta_dot[i - first]; Derived: the model without
  // slips.
  // The model's constants and the arrays are read into locals once: the stores to `out` could
  // otherwise alias them and make the compiler load them again at every point.
  template <bool Derived>
  void controls(std::size_t begin, std::size_t end, std::size_t first,
                std::span<const double> theta_of, std::span<const double> theta_dot_of,
                std::span<double> out_of) const {
    const ScaledModel& m = dynamics_.model();
    const double a_l = m.a_l, c = m.c, K2_over_m = m.K2_over_m, eps = m.eps;
    const double one_minus_K1 = 1.0 - m.K1, one_plus_K1 = 1.0 + m.K1;
    const bool k2_13 = m.slips.k2_13, thrust_13 = m.slips.thrust_13;
    const double *gamma = gamma_.data(), *v = v_.data(), *C = C_.data();
    const double *normal = normal_.data(), *lift_gamma = lift_gamma_.data();
    const double* theta = theta_of.data();
    const double* theta_dot = theta_dot_of.data();
    double* out = out_of.data();
    const Block& b = block_;
    for (std::size_t i = begin; i < end; ++i) {
      const std::size_t j = i - begin, caller = i - first;
      const double alpha = theta[caller] - gamma[i];
      const double sin_alpha = b.sine[j];
      // physical_thrust_root, lift_without_controls and transform_controls
      const double u_x = 2.0 * C[i] / b.denominator[j];
      const double rate = Derived || !k2_13 ? theta_dot[caller] : 0.0;
      const double lift =
          a_l * v[i] * v[i] * (1.0 + c * alpha) - lift_gamma[i] - K2_over_m * v[i] * rate;
      if constexpr (Derived) {
        out[caller] = (normal[i] - lift - one_minus_K1 * u_x * sin_alpha) / eps;
      } else {
        const double thrust_term =
            thrust_13 ? one_plus_K1 * u_x * sin_alpha : -(one_minus_K1 * u_x * sin_alpha);
        out[caller] = (normal[i] - lift + thrust_term) / eps;
      }
    }
  }

  // Where the transform has no solution: the full evaluation throws the InversionError with the
  // state and the reason.
  [[gnu::noinline]] double full_evaluation(std::size_t i, double theta, double theta_dot) const {
    return dynamics_(theta, theta_dot, t_[i], side_[i]);
  }

  // flight_path_of without alpha (it changes with the iterate).
  static FlightPath speed_and_path_angle(double x_dot, double z_dot) {
    FlightPath p;
    p.v = std::sqrt(x_dot * x_dot + z_dot * z_dot);
    p.cos_gamma = x_dot / p.v;
    p.sin_gamma = z_dot / p.v;
    p.gamma = std::atan2(z_dot, x_dot);
    return p;
  }

  static bool same_bits(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  }

  void add_point(const FlightPath& path, const Demand& d) {
    const ScaledModel& m = dynamics_.model();
    const double normal = (d.v_z + 1.0) * path.cos_gamma - d.v_x * path.sin_gamma;
    const double tangential = d.v_x * path.cos_gamma + (d.v_z + 1.0) * path.sin_gamma;
    const double v2 = path.v * path.v;
    const double k = m.K3 / v2;
    const double C = k * normal * normal + m.a_d * v2 + tangential;
    const bool valid = path.v > 0.0 && std::isfinite(path.v);  // as flight_path checks it
    gamma_.push_back(path.gamma);
    sin_gamma_.push_back(path.sin_gamma);
    cos_gamma_.push_back(path.cos_gamma);
    v_.push_back(path.v);
    k_.push_back(k);
    normal_.push_back(normal);
    // No flight path: C = NaN fails the discriminant's test, and the full evaluation reports it.
    C_.push_back(valid ? C : std::numeric_limits<double>::quiet_NaN());
    lift_gamma_.push_back(m.K1 * path.cos_gamma);
  }

  const InternalDynamics& dynamics_;
  ScratchVector<double> t_;
  ScratchVector<int> side_;
  // Per point: gamma, its sine and cosine, v, K3/v^2, N, C = k N^2 + a_d v^2 + T, K1 cos(gamma).
  ScratchVector<double> gamma_, sin_gamma_, cos_gamma_, v_, k_, normal_, C_, lift_gamma_;
  Block block_;
};

}  // namespace

std::unique_ptr<SaddleDynamics::PointEvaluation> SaddleDynamics::at_points(
    std::vector<double> t, std::vector<int> side) const {
  return std::make_unique<PointwiseEvaluation>(*this, std::move(t), std::move(side));
}

std::unique_ptr<SaddleDynamics::PointEvaluation> InternalDynamics::at_points(
    std::vector<double> t, std::vector<int> side) const {
  if (model_.slips.quadratic_14) {
    return std::make_unique<PrintedQuadraticEvaluation>(*this, std::move(t), std::move(side));
  }
  return std::make_unique<CommandPathEvaluation>(*this, std::move(t), std::move(side));
}

// ---- grid and horizon --------------------------------------------------------------------------

InversionGrid make_inversion_grid(double start, double end, const std::vector<double>& breakpoints,
                                  double step_s) {
  if (!(step_s > 0.0) || !(end > start)) {
    throw InputError(fmt::format("inversion grid: need end > start and step > 0 (got [{}, {}], {})",
                                 start, end, step_s));
  }
  // Size limit, before anything is allocated: 2e6 nodes (about 300 MB per 1e6 nodes, measured).
  const double nodes = (end - start) / step_s + static_cast<double>(breakpoints.size()) + 2.0;
  if (!(nodes <= 2e6)) {
    throw InputError(fmt::format(
        "inversion grid: [{:g}, {:g}] s at step {:g} s needs {:.3g} nodes, more than the limit 2e6",
        start, end, step_s, nodes));
  }
  std::vector<double> knots{start};
  for (double b : breakpoints) {
    if (b > start && b < end) knots.push_back(b);
  }
  knots.push_back(end);
  std::vector<long> steps(knots.size() - 1);
  std::size_t size = 1;
  for (std::size_t k = 1; k < knots.size(); ++k) {
    const double length = knots[k] - knots[k - 1];
    steps[k - 1] = std::max<long>(1, std::lround(std::ceil(length / step_s - 1e-9)));
    size += static_cast<std::size_t>(steps[k - 1]);
  }
  InversionGrid grid;
  grid.t = take_scratch<double>(size);  // the caller's: storage the inversions' pool had
  grid.t.push_back(start);
  grid.knot_index.push_back(0);
  for (std::size_t k = 1; k < knots.size(); ++k) {
    const double length = knots[k] - knots[k - 1];
    const double h = length / static_cast<double>(steps[k - 1]);
    const long segment_steps = steps[k - 1];
    for (long i = 1; i < segment_steps; ++i)
      grid.t.push_back(knots[k - 1] + static_cast<double>(i) * h);
    grid.t.push_back(knots[k]);
    grid.knot_index.push_back(grid.t.size() - 1);
  }
  return grid;
}

InversionHorizon choose_horizon(const SaddleDynamics& d, double relative_tolerance) {
  if (!(relative_tolerance > 0.0 && relative_tolerance < 1.0)) {
    throw InputError(
        fmt::format("inversion: truncation tolerance {} must be in (0, 1)", relative_tolerance));
  }
  // Before the manoeuvre the bounded solution is the unstable mode run backward, ~exp(lu t);
  // after it the stable mode, ~exp(ls (t - T)).
  const double e_folds = -std::log(relative_tolerance);
  return {e_folds / d.unstable_eigenvalue(), e_folds / -d.stable_eigenvalue()};
}

InversionGrid inversion_grid_for(const SaddleDynamics& d, double step_s,
                                 double truncation_tolerance) {
  const std::vector<double> breakpoints = d.breakpoints();
  const InversionHorizon horizon = choose_horizon(d, truncation_tolerance);
  const double first = breakpoints.empty() ? 0.0 : breakpoints.front();
  const double last = breakpoints.empty() ? 0.0 : breakpoints.back();
  return make_inversion_grid(first - horizon.before_s, last + horizon.after_s, breakpoints, step_s);
}

namespace {

// The interior knots of `grid` (every knot but its ends).
std::vector<std::size_t> interior_knots(const InversionGrid& grid) {
  std::vector<std::size_t> knots;
  for (std::size_t k = 1; k + 1 < grid.knot_index.size(); ++k) knots.push_back(grid.knot_index[k]);
  return knots;
}

// F prepared at the nodes [0, count) of `grid` from the right, and at `knots` from the left.
std::unique_ptr<SaddleDynamics::PointEvaluation> right_points(const SaddleDynamics& d,
                                                              const InversionGrid& grid,
                                                              std::size_t count) {
  std::vector<double> nodes = take_scratch<double>(count);
  nodes.assign(grid.t.begin(), grid.t.begin() + static_cast<std::ptrdiff_t>(count));
  std::vector<int> right = take_scratch<int>(count);
  right.assign(count, +1);
  return d.at_points(std::move(nodes), std::move(right));
}

std::unique_ptr<SaddleDynamics::PointEvaluation> left_points(
    const SaddleDynamics& d, const InversionGrid& grid, const std::vector<std::size_t>& knots) {
  std::vector<double> t;
  for (const std::size_t k : knots) t.push_back(grid.t[k]);
  return d.at_points(std::move(t), std::vector<int>(knots.size(), -1));
}

}  // namespace

SharedGridPoints::SharedGridPoints(const SaddleDynamics& d, InversionGrid grid)
    : grid_(std::move(grid)), knots_(interior_knots(grid_)) {
  right_ = right_points(d, grid_, grid_.t.size());
  left_of_knots_ = left_points(d, grid_, knots_);
}

std::optional<std::size_t> SharedGridPoints::match(InversionGrid& window) const {
  const std::vector<double>& g = grid_.t;
  const std::vector<double>& w = window.t;
  const std::size_t n = w.size();
  if (n < 2 || g.size() < n) return std::nullopt;
  const double tolerance = 1e-9 * (w.back() - w.front()) / static_cast<double>(n - 1);
  const auto start = std::lower_bound(g.begin(), g.end(), w.front() - tolerance);
  const std::size_t offset = static_cast<std::size_t>(start - g.begin());
  if (offset + n > g.size()) return std::nullopt;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(std::abs(g[offset + i] - w[i]) <= tolerance)) return std::nullopt;
  }
  // The same interior knots: the window's, and the grid's strictly inside the slice.
  const std::vector<std::size_t> inside = interior_knots(window);
  const auto from = std::upper_bound(knots_.begin(), knots_.end(), offset);
  const auto to = std::lower_bound(knots_.begin(), knots_.end(), offset + n - 1);
  if (static_cast<std::size_t>(to - from) != inside.size()) return std::nullopt;
  for (std::size_t k = 0; k < inside.size(); ++k) {
    if (from[static_cast<std::ptrdiff_t>(k)] != offset + inside[k]) return std::nullopt;
  }
  std::copy(g.begin() + static_cast<std::ptrdiff_t>(offset),
            g.begin() + static_cast<std::ptrdiff_t>(offset + n), window.t.begin());
  return offset;
}

GridSecondDerivatives::GridSecondDerivatives(const SaddleDynamics& d, const InversionGrid& grid,
                                             std::size_t count)
    : count_(std::min(count, grid.t.size())) {
  set_knots(grid);
  own_nodes_ = right_points(d, grid, count_);
  own_left_of_knots_ = left_points(d, grid, knots_);
  nodes_ = own_nodes_.get();
  left_of_knots_ = own_left_of_knots_.get();
}

GridSecondDerivatives::GridSecondDerivatives(SharedGridPoints& shared, std::size_t offset,
                                             const InversionGrid& grid, std::size_t count)
    : nodes_(shared.right_.get()),
      left_of_knots_(shared.left_of_knots_.get()),
      count_(std::min(count, grid.t.size())),
      node_offset_(offset) {
  set_knots(grid);
  if (!knots_.empty()) {  // consecutive among the shared ones (SharedGridPoints::match)
    knot_offset_ = static_cast<std::size_t>(
        std::lower_bound(shared.knots_.begin(), shared.knots_.end(), offset + knots_.front()) -
        shared.knots_.begin());
  }
}

void GridSecondDerivatives::set_knots(const InversionGrid& grid) {
  for (const std::size_t k : interior_knots(grid)) {
    if (k < count_) knots_.push_back(k);
  }
  knot_theta_.resize(knots_.size());
  knot_theta_dot_.resize(knots_.size());
  knot_values_.resize(knots_.size());
}

void GridSecondDerivatives::evaluate(BoundedSolution& s) {
  s.theta_ddot_right.resize(s.theta.size());
  nodes_->evaluate_range(node_offset_, std::span(s.theta).first(count_),
                         std::span(s.theta_dot).first(count_),
                         std::span(s.theta_ddot_right).first(count_));
  for (std::size_t k = 0; k < knots_.size(); ++k) {
    knot_theta_[k] = s.theta[knots_[k]];
    knot_theta_dot_[k] = s.theta_dot[knots_[k]];
  }
  left_of_knots_->evaluate_range(knot_offset_, knot_theta_, knot_theta_dot_, knot_values_);
}

void GridSecondDerivatives::fill(BoundedSolution& s) {
  evaluate(s);
  s.theta_ddot_left.assign(s.theta_ddot_right.begin(), s.theta_ddot_right.end());
  for (std::size_t k = 0; k < knots_.size(); ++k) s.theta_ddot_left[knots_[k]] = knot_values_[k];
}

void fill_second_derivatives(const SaddleDynamics& d, BoundedSolution& s) {
  GridSecondDerivatives(d, s.grid).fill(s);
}

// ---- independent residual ----------------------------------------------------------------------

namespace {

// The residual's stencils on the nodes away from the knots, with F(i) the right-hand side at
// node i: the dynamics' own evaluation, or values the caller has already computed.
template <class RightHandSide>
double residual_on_grid(const SaddleDynamics& d, const InversionGrid& grid,
                        const std::vector<double>& theta, const std::vector<double>& theta_dot,
                        const RightHandSide& F) {
  const std::vector<double>& t = grid.t;
  double worst = 0.0;
  for (std::size_t k = 0; k + 1 < grid.knot_index.size(); ++k) {
    const std::size_t a = grid.knot_index[k], b = grid.knot_index[k + 1];
    if (b - a < 4) continue;
    const double h = (t[b] - t[a]) / static_cast<double>(b - a);
    // Fourth-order central differences away from the knots, where theta is smooth.
    for (std::size_t i = a + 2; i + 2 <= b; ++i) {
      const double* y = &theta[i];
      const double second = (-y[-2] + 16 * y[-1] - 30 * y[0] + 16 * y[1] - y[2]) / (12 * h * h);
      const double first_derivative = (y[-2] - 8 * y[-1] + 8 * y[1] - y[2]) / (12 * h);
      worst = std::max(worst, std::abs(second - F(i)));
      worst = std::max(worst, d.unstable_eigenvalue() * std::abs(first_derivative - theta_dot[i]));
    }
  }
  return worst;
}

}  // namespace

double inversion_residual(const SaddleDynamics& d, const BoundedSolution& s) {
  return residual_on_grid(d, s.grid, s.theta, s.theta_dot, [&](std::size_t i) {
    return d(s.theta[i], s.theta_dot[i], s.grid.t[i]);
  });
}

double inversion_residual_from_right_values(const SaddleDynamics& d, const BoundedSolution& s) {
  return residual_on_grid(d, s.grid, s.theta, s.theta_dot,
                          [&](std::size_t i) { return s.theta_ddot_right[i]; });
}

// ---- interpolation -----------------------------------------------------------------------------

BoundedPitchReference::BoundedPitchReference(BoundedSolution solution)
    : solution_(std::move(solution)), uniform_step_hint_(0.0) {
  const std::size_t n = solution_.grid.t.size();
  if (n < 2 || solution_.theta.size() != n || solution_.theta_dot.size() != n ||
      solution_.theta_ddot_left.size() != n || solution_.theta_ddot_right.size() != n) {
    throw InputError("bounded pitch reference: solution arrays do not match the grid");
  }
  uniform_step_hint_ =
      (solution_.grid.t.back() - solution_.grid.t.front()) / static_cast<double>(n - 1);
}

namespace {

struct Quintic {
  double value, derivative, second;
};

// Quintic Hermite on [0, h] through (y, y', y'') at both ends, evaluated at s.
Quintic quintic_hermite(double h, double s, double y0, double d0, double s0, double y1, double d1,
                        double s1) {
  const double u = s / h;
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u;
  // Basis functions and their derivatives in u.
  const double H0 = 1 - 10 * u3 + 15 * u4 - 6 * u5, H1 = u - 6 * u3 + 8 * u4 - 3 * u5;
  const double H2 = 0.5 * (u2 - 3 * u3 + 3 * u4 - u5), H5 = 10 * u3 - 15 * u4 + 6 * u5;
  const double H4 = -4 * u3 + 7 * u4 - 3 * u5, H3 = 0.5 * (u3 - 2 * u4 + u5);
  const double dH0 = -30 * u2 + 60 * u3 - 30 * u4, dH1 = 1 - 18 * u2 + 32 * u3 - 15 * u4;
  const double dH2 = 0.5 * (2 * u - 9 * u2 + 12 * u3 - 5 * u4), dH5 = 30 * u2 - 60 * u3 + 30 * u4;
  const double dH4 = -12 * u2 + 28 * u3 - 15 * u4, dH3 = 0.5 * (3 * u2 - 8 * u3 + 5 * u4);
  const double ddH0 = -60 * u + 180 * u2 - 120 * u3, ddH1 = -36 * u + 96 * u2 - 60 * u3;
  const double ddH2 = 0.5 * (2 - 18 * u + 36 * u2 - 20 * u3), ddH5 = 60 * u - 180 * u2 + 120 * u3;
  const double ddH4 = -24 * u + 84 * u2 - 60 * u3, ddH3 = 0.5 * (6 * u - 24 * u2 + 20 * u3);
  Quintic q;
  q.value = H0 * y0 + h * H1 * d0 + h * h * H2 * s0 + H5 * y1 + h * H4 * d1 + h * h * H3 * s1;
  q.derivative =
      (dH0 * y0 + h * dH1 * d0 + h * h * dH2 * s0 + dH5 * y1 + h * dH4 * d1 + h * h * dH3 * s1) / h;
  q.second = (ddH0 * y0 + h * ddH1 * d0 + h * h * ddH2 * s0 + ddH5 * y1 + h * ddH4 * d1 +
              h * h * ddH3 * s1) /
             (h * h);
  return q;
}

}  // namespace

std::size_t BoundedPitchReference::interval_of(double t) const {
  // The same interval as upper_bound - 1, found from the mean step and a local search: the grid
  // is uniform on each segment, so the guess is off by a few nodes at most. O(1) per call (the
  // closed loop asks for the reference at every rhs evaluation and output).
  const std::vector<double>& grid = solution_.grid.t;
  const double guess = (t - grid.front()) / uniform_step_hint_;
  auto i = std::min(static_cast<std::size_t>(std::max(guess, 0.0)), grid.size() - 2);
  while (i > 0 && grid[i] > t) --i;
  while (i + 2 < grid.size() && grid[i + 1] <= t) ++i;
  return i;
}

PitchReferencePoint BoundedPitchReference::at(double t) const {
  const BoundedSolution& s = solution_;
  const std::vector<double>& grid = s.grid.t;
  if (t <= grid.front() || t >= grid.back()) {
    // Outside the horizon the bounded solution is trim to within the truncation tolerance.
    return {t <= grid.front() ? s.theta.front() : s.theta.back(), 0.0};
  }
  const std::size_t i = interval_of(t);
  const double h = grid[i + 1] - grid[i];
  const Quintic q =
      quintic_hermite(h, t - grid[i], s.theta[i], s.theta_dot[i], s.theta_ddot_right[i],
                      s.theta[i + 1], s.theta_dot[i + 1], s.theta_ddot_left[i + 1]);
  return {q.value, q.derivative};
}

double BoundedPitchReference::theta_ddot(double t) const {
  const BoundedSolution& s = solution_;
  const std::vector<double>& grid = s.grid.t;
  if (t <= grid.front() || t >= grid.back()) return 0.0;
  const std::size_t i = interval_of(t);
  const double h = grid[i + 1] - grid[i];
  return quintic_hermite(h, t - grid[i], s.theta[i], s.theta_dot[i], s.theta_ddot_right[i],
                         s.theta[i + 1], s.theta_dot[i + 1], s.theta_ddot_left[i + 1])
      .second;
}

nlohmann::json BoundedPitchReference::describe() const {
  return {{"type", "bounded_solution"},
          {"method", solution_.method},
          {"grid_points", solution_.grid.t.size()},
          {"start_s", solution_.grid.t.front()},
          {"end_s", solution_.grid.t.back()}};
}

nlohmann::json to_json(const InversionIteration& it) {
  return {
      {"iteration", it.iteration}, {"update_rad", it.update_rad}, {"residual_41", it.residual_41}};
}

}  // namespace ctol
