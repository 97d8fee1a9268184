// The noncausal Picard iteration (Devasia, Chen and Paden 1996) on a grid: each iterate solves
// the linear saddle for the nonlinear remainder of the one before, the stable mode forward and
// the unstable mode backward. What depends on the grid alone (the decay factors, the quadrature
// weights) is computed once per inversion, the weights looked up when an inversion before had
// the same step (segment_weights); each pass pays F at the nodes, the remainder, one
// quadrature per interval and mode, and the two recurrences. The arrays are allocated once per
// inversion, in storage from the thread's pool (scratch_buffers.hpp); no pass allocates but for
// the history's entry.
#include "picard_on_grid.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <functional>
#include <unordered_map>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"
#include "inversion_history.hpp"
#include "scratch_buffers.hpp"

namespace ctol {

namespace {

// Weights of  int_0^h exp(mu (h - s)) p(s) ds  (forward) where p interpolates the values at the
// stencil nodes 0, h, ..., (p-1) h and the interval is [j h, (j+1) h]; computed with 8-point
// Gauss-Legendre, exact to rounding for these smooth integrands.
std::vector<double> exponential_weights(double mu, double h, int points, int j) {
  static constexpr double x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                  -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                  0.7966664774136267,  0.9602898564975363};
  static constexpr double w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                  0.2223810344533745, 0.1012285362903763};
  std::vector<double> weights(static_cast<std::size_t>(points), 0.0);
  for (int q = 0; q < 8; ++q) {
    const double s = 0.5 * h * (x[q] + 1.0);  // position inside the interval
    const double kernel = std::exp(mu * (h - s)) * 0.5 * h * w[q];
    const double position = static_cast<double>(j) + s / h;  // in stencil node units
    for (int i = 0; i < points; ++i) {
      double basis = 1.0;
      for (int m = 0; m < points; ++m) {
        if (m != i) basis *= (position - m) / static_cast<double>(i - m);
      }
      weights[static_cast<std::size_t>(i)] += kernel * basis;
    }
  }
  return weights;
}

// The weights of every stencil position j = 0, ..., points - 2 of a segment, one set of
// `points` after another: exponential_weights, remembered per thread by the exact bits of its
// arguments (a pure function, so a lookup gives the same numbers). The thousands of windows of a
// preview have a handful of distinct steps, their lengths differing in the last bits only, so
// most of their kernels are looked up rather than integrated again. At most 256 entries.
const std::vector<double>& segment_weights(double rate, double h, int points) {
  struct Key {
    std::uint64_t rate, h;
    int points;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      std::size_t seed = std::hash<std::uint64_t>{}(k.rate);
      for (const std::uint64_t part : {k.h, static_cast<std::uint64_t>(k.points)})
        seed ^=
            std::hash<std::uint64_t>{}(part) + 0x9e3779b97f4a7c15ULL + (seed << 6) + (seed >> 2);
      return seed;
    }
  };
  thread_local std::unordered_map<Key, std::vector<double>, KeyHash> remembered;
  const Key key{std::bit_cast<std::uint64_t>(rate), std::bit_cast<std::uint64_t>(h), points};
  if (const auto found = remembered.find(key); found != remembered.end()) return found->second;
  if (remembered.size() >= 256) remembered.clear();
  std::vector<double> weights;
  weights.reserve(static_cast<std::size_t>(points * (points - 1)));
  for (int j = 0; j < points - 1; ++j) {
    const std::vector<double> w = exponential_weights(rate, h, points, j);
    weights.insert(weights.end(), w.begin(), w.end());
  }
  return remembered.emplace(key, std::move(weights)).first->second;
}

// sum_i weight[i] stencil[i stride], i = 0, ..., P - 1 in this order (P = 0: `points` terms).
template <int P>
double stencil_sum(const double* weight, const double* stencil, long stride, int points) {
  const int count = P > 0 ? P : points;
  double sum = 0.0;
  for (int i = 0; i < count; ++i) sum += weight[i] * stencil[i * stride];
  return sum;
}

// One mode w' = mu w + rho(t) of the saddle on a grid, integrated in the direction in which it
// decays: forward if mu < 0, backward if mu > 0 (then as u' = -mu u - rho(T - s)). On a segment
// of n intervals of length h between knots,
//   w(next node) = exp(-|mu| h) w(node) + sign * integral over the interval,
// the integral from the interpolant of rho on a stencil of `points` nodes around the interval,
// kept inside the segment.
class ModeKernel {
 public:
  ModeKernel(double mu, const InversionGrid& grid, int stencil_points)
      : forward_(mu < 0.0), sign_(forward_ ? 1.0 : -1.0) {
    const double rate = forward_ ? mu : -mu;
    const std::vector<double>& t = grid.t;
    const std::vector<std::size_t>& knots = grid.knot_index;
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      Segment s;
      s.first = knots[k];
      s.intervals = static_cast<long>(knots[k + 1] - knots[k]);
      const double h = (t[knots[k + 1]] - t[knots[k]]) / static_cast<double>(s.intervals);
      s.points = std::min<int>(stencil_points, static_cast<int>(s.intervals) + 1);
      s.weights = segment_weights(rate, h, s.points);
      s.decay = std::exp(rate * h);
      segments_.push_back(std::move(s));
    }
  }

  bool forward() const { return forward_; }
  std::size_t segments() const { return segments_.size(); }
  // Segment k: its first node, its number of intervals and exp(-|mu| h) on it.
  std::size_t first(std::size_t k) const { return segments_[k].first; }
  long intervals(std::size_t k) const { return segments_[k].intervals; }
  double decay(std::size_t k) const { return segments_[k].decay; }

  // sign * integral of each interval [i, i+1] of segment k into integral[i], from rho at the
  // segment's nodes (rho[m] at node first + m).
  void integrals(std::size_t k, const double* rho, double* integral) const {
    const Segment& s = segments_[k];
    const int p = s.points;
    const long n = s.intervals, half = p / 2 - 1;
    // Steps in the direction of integration: the stencil starts `half` nodes before the step's
    // interval, except near the ends of the segment. Steps [lo, hi) are away from both.
    const long lo = std::min(half, n), hi = std::max(lo, n - p + 2 + half);
    for (long step = 0; step < lo; ++step) one_integral(s, step, rho, integral);
    if (p == 6) {
      interior<6>(s, lo, hi, rho, integral);
    } else {
      interior<0>(s, lo, hi, rho, integral);
    }
    for (long step = hi; step < n; ++step) one_integral(s, step, rho, integral);
  }

 private:
  struct Segment {
    std::size_t first = 0;  // the node at the segment's start
    long intervals = 0;
    int points = 0;  // of the stencil
    double decay = 0.0;
    std::vector<double> weights;  // points - 1 sets of `points`: interval j of the stencil
  };

  void one_integral(const Segment& s, long step, const double* rho, double* integral) const {
    const int p = s.points;
    const long n = s.intervals;
    const long start = std::clamp<long>(step - (p / 2 - 1), 0, n - (p - 1));
    const double* weight = s.weights.data() + (step - start) * p;
    if (forward_) {
      integral[s.first + static_cast<std::size_t>(step)] =
          sign_ * stencil_sum<0>(weight, rho + start, 1, p);
    } else {  // the stencil runs backward from node n - start
      integral[s.first + static_cast<std::size_t>(n - 1 - step)] =
          sign_ * stencil_sum<0>(weight, rho + (n - start), -1, p);
    }
  }

  // Steps [lo, hi): the same weights for all, independent of each other (the compiler may
  // compute several at once, each with the same operations in the same order).
  template <int P>
  void interior(const Segment& s, long lo, long hi, const double* rho, double* integral) const {
    const int p = s.points;
    const long n = s.intervals, half = p / 2 - 1;
    const double* weight = s.weights.data() + half * p;
    double* out = integral + s.first;
    if (forward_) {
      for (long step = lo; step < hi; ++step)
        out[step] = sign_ * stencil_sum<P>(weight, rho + (step - half), 1, p);
    } else {  // interval q = n - 1 - step, stencil from node q + 1 + half backward
      for (long q = n - hi; q < n - lo; ++q)
        out[q] = sign_ * stencil_sum<P>(weight, rho + (q + 1 + half), -1, p);
    }
  }

  bool forward_;
  double sign_;
  std::vector<Segment> segments_;
};

// The modal split of y = (theta~, theta~'): y = V w, V = [[1, 1], [ls, lu]], V^-1 (0, r) =
// (-r, r) / (lu - ls).
struct ModalSplit {
  double ls, lu, a43, a44, theta0, inverse_gap;
  explicit ModalSplit(const SaddleDynamics& d)
      : ls(d.stable_eigenvalue()),
        lu(d.unstable_eigenvalue()),
        a43(d.a43()),
        a44(d.a44()),
        theta0(d.trim_theta()),
        inverse_gap(1.0 / (lu - ls)) {}
};

// The noncausal kernel on one grid: the stable mode forward from the start, the unstable mode
// backward from the end, each driven by its share of the remainder.
class NoncausalKernel {
 public:
  NoncausalKernel(const SaddleDynamics& d, const InversionGrid& grid, int stencil_points)
      : split_(d),
        stable_(split_.ls, grid, stencil_points),
        unstable_(split_.lu, grid, stencil_points),
        w_s_(ScratchVector<double>::zeroed(grid.t.size())),
        w_u_(ScratchVector<double>::zeroed(grid.t.size())),
        integral_s_(ScratchVector<double>::zeroed(grid.t.size() - 1)),
        integral_u_(ScratchVector<double>::zeroed(grid.t.size() - 1)) {
    // set_linearisation makes ls < 0 < lu: the stable mode runs forward, the unstable backward.
    if (!stable_.forward() || unstable_.forward()) {
      throw InversionError("stable inversion: the linearisation is not a saddle",
                           InversionFailure::not_saddle);
    }
    std::size_t longest = 0;
    for (std::size_t k = 0; k + 1 < grid.knot_index.size(); ++k)
      longest = std::max(longest, grid.knot_index[k + 1] - grid.knot_index[k]);
    rho_s_ = ScratchVector<double>::zeroed(longest + 1);
    rho_u_ = ScratchVector<double>::zeroed(longest + 1);
  }

  const ModalSplit& split() const { return split_; }

  // The modes of the next iterate from the remainder of `s`, with the stable mode entering at
  // `stable_start` and the unstable mode leaving the end at 0. F from theta_ddot_right of `s`,
  // and from `left_at_knots` at the end of each segment but the last.
  void propagate(const BoundedSolution& s, const std::vector<double>& left_at_knots,
                 double stable_start) {
    const std::vector<std::size_t>& knots = s.grid.knot_index;
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      const std::size_t b = knots[k + 1];
      remainder_on_segment(s, knots[k], b,
                           k + 2 < knots.size() ? left_at_knots[k] : s.theta_ddot_right[b]);
      stable_.integrals(k, rho_s_.data(), integral_s_.data());
      unstable_.integrals(k, rho_u_.data(), integral_u_.data());
    }
    recurrences(stable_start);
  }

  // The next iterate theta = theta0 + w_s + w_u, theta' = ls w_s + lu w_u; returns max |change|.
  // Not inlined: the caller passes the result to fmt by reference, and the stores to theta
  // could then alias it, which keeps the running maximum in memory.
  [[gnu::noinline]] double apply_update(BoundedSolution& s) const {
    const double theta0 = split_.theta0, ls = split_.ls, lu = split_.lu;
    const double *w_s = w_s_.data(), *w_u = w_u_.data();
    double* theta = s.theta.data();
    double* theta_dot = s.theta_dot.data();
    double update = 0.0;
    for (std::size_t i = 0; i < s.theta.size(); ++i) {
      const double new_theta = theta0 + w_s[i] + w_u[i];
      const double change = std::abs(new_theta - theta[i]);
      if (update < change) update = change;  // std::max, kept in a register
      theta[i] = new_theta;
      theta_dot[i] = ls * w_s[i] + lu * w_u[i];
    }
    return update;
  }

 private:
  // scale * r on the segment [a, b] for both modes, r = F - a43 theta~ - a44 theta~' the
  // nonlinear remainder of the iterate, with F one-sided at the knots: from the right at a, the
  // left at b (F_b).
  void remainder_on_segment(const BoundedSolution& s, std::size_t a, std::size_t b, double F_b) {
    const double a43 = split_.a43, a44 = split_.a44, theta0 = split_.theta0;
    const double scale_s = -split_.inverse_gap, scale_u = split_.inverse_gap;
    const double* F = s.theta_ddot_right.data();
    const double* theta = s.theta.data();
    const double* theta_dot = s.theta_dot.data();
    double* rho_s = rho_s_.data();
    double* rho_u = rho_u_.data();
    for (std::size_t i = a; i < b; ++i) {
      const double r = F[i] - a43 * (theta[i] - theta0) - a44 * theta_dot[i];
      rho_s[i - a] = scale_s * r;
      rho_u[i - a] = scale_u * r;
    }
    const double r = F_b - a43 * (theta[b] - theta0) - a44 * theta_dot[b];
    rho_s[b - a] = scale_s * r;
    rho_u[b - a] = scale_u * r;
  }

  // Two independent chains, the stable mode forward over the intervals i = 0, 1, ... and the
  // unstable mode backward over j = n - 2, n - 3, ..., advanced in one loop so that the
  // processor overlaps their latencies; in runs where neither leaves its segment (its decay).
  void recurrences(double stable_start) {
    const long n = static_cast<long>(w_s_.size());
    double value_s = stable_start, value_u = 0.0;
    w_s_[0] = value_s;
    w_u_[static_cast<std::size_t>(n - 1)] = value_u;
    double* w_s = w_s_.data();
    double* w_u = w_u_.data();
    const double* integral_s = integral_s_.data();
    const double* integral_u = integral_u_.data();
    std::size_t ks = 0, ku = unstable_.segments() - 1;
    for (long i = 0; i + 1 < n;) {
      const long end_s = static_cast<long>(stable_.first(ks)) + stable_.intervals(ks);
      const long begin_u = static_cast<long>(unstable_.first(ku));
      const long run = std::min(end_s - i, (n - 2 - i) - begin_u + 1);
      const double decay_s = stable_.decay(ks), decay_u = unstable_.decay(ku);
      for (const long stop = i + run; i < stop; ++i) {
        value_s = decay_s * value_s + integral_s[i];
        w_s[i + 1] = value_s;
        const long j = n - 2 - i;
        value_u = decay_u * value_u + integral_u[j];
        w_u[j] = value_u;
      }
      if (i == end_s) ++ks;
      if (n - 2 - i < begin_u && ku > 0) --ku;
    }
  }

  ModalSplit split_;
  ModeKernel stable_, unstable_;
  ScratchVector<double> rho_s_, rho_u_, w_s_, w_u_, integral_s_, integral_u_;
};

void check_picard_options(const InversionOptions& options) {
  if (!(options.tolerance_rad > 0.0) || options.max_iterations < 1 || options.stencil_points < 2 ||
      options.stencil_points > 10) {
    throw InputError(
        "stable inversion: bad options (tolerance > 0, iterations >= 1, 2 <= "
        "stencil points <= 10)");
  }
}

// The Picard passes on `solution` (its grid and first iterate set) until an update is below the
// tolerance; InversionError when they do not converge or diverge.
void iterate(const SaddleDynamics& d, const InversionOptions& options, double stable_start,
             NoncausalKernel& kernel, GridSecondDerivatives& second_derivatives,
             BoundedSolution& solution) {
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    second_derivatives.evaluate(solution);  // F of this iterate, both sides of each knot
    // The residual of (41) of the iterate before, from the F just evaluated at its grid values.
    if (options.compute_residual && !solution.history.empty()) {
      solution.history.back().residual_41 = inversion_residual_from_right_values(d, solution);
    }
    kernel.propagate(solution, second_derivatives.left_at_knots(), stable_start);
    const double update = kernel.apply_update(solution);
    if (!std::isfinite(update)) {
      throw InversionError(
          fmt::format("stable inversion: Picard iterate {} is not finite", iteration),
          InversionFailure::not_finite, updates_of(solution.history));
    }
    solution.history.push_back({iteration, update, 0.0});  // its residual: at the next evaluation
    if (update < options.tolerance_rad) break;
    const bool growing = solution.history.size() >= 4 &&
                         update > solution.history[solution.history.size() - 4].update_rad;
    if (iteration == options.max_iterations || growing) {
      throw InversionError(
          fmt::format(
              "stable inversion: Picard iteration {} after {} iterations (update {:.3g} rad > "
              "tolerance {:.3g}); updates:{}",
              growing ? "diverges" : "does not converge", iteration, update, options.tolerance_rad,
              format_update_history(solution.history)),
          growing ? InversionFailure::growing : InversionFailure::out_of_iterations,
          updates_of(solution.history));
    }
  }
}

}  // namespace

BoundedSolution invert_picard(const SaddleDynamics& d, const InversionOptions& options) {
  check_picard_options(options);
  return picard_on_grid(d, inversion_grid_for(d, options.step_s, options.truncation_tolerance), 0.0,
                        options);
}

BoundedSolution picard_on_grid(const SaddleDynamics& d, InversionGrid grid, double stable_start,
                               const InversionOptions& options, const PicardWindow& window) {
  check_picard_options(options);
  BoundedSolution solution;
  solution.method = "picard";
  solution.trim_theta = d.trim_theta();
  solution.grid = std::move(grid);
  const std::size_t n = solution.grid.t.size();
  NoncausalKernel kernel(d, solution.grid, options.stencil_points);
  // The result's storage from the pool: pages touched already (scratch_buffers.hpp).
  solution.theta = take_scratch<double>(n);
  solution.theta_dot = take_scratch<double>(n);
  solution.theta_ddot_right = take_scratch<double>(n);
  solution.theta_ddot_left = take_scratch<double>(n);
  solution.theta.assign(n, kernel.split().theta0);
  solution.theta_dot.assign(n, 0.0);
  if (window.first_iterate) {
    window.first_iterate(solution.grid, solution.theta, solution.theta_dot);
  }
  // F at the nodes, of each iterate, and of the result's start alone (where that is what the
  // caller keeps and no residual needs F at every node).
  const auto second_derivatives_on = [&](std::size_t nodes) {
    return window.shared
               ? GridSecondDerivatives(*window.shared, window.offset, solution.grid, nodes)
               : GridSecondDerivatives(d, solution.grid, nodes);
  };
  const std::size_t kept = window.second_derivative_nodes;
  GridSecondDerivatives second_derivatives = second_derivatives_on(n);
  iterate(d, options, stable_start, kernel, second_derivatives, solution);
  // theta'' of the result; of its start only where that is all the caller keeps (the residual
  // needs F at every node).
  if (kept < n && !options.compute_residual) {
    second_derivatives_on(kept).fill(solution);
  } else {
    second_derivatives.fill(solution);
  }
  if (options.compute_residual) {
    solution.history.back().residual_41 = inversion_residual_from_right_values(d, solution);
  }
  if (kept < n) {
    solution.theta_ddot_right.resize(kept);
    solution.theta_ddot_left.resize(kept);
  }
  return solution;
}

}  // namespace ctol
