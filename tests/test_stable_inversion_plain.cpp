// The Picard iteration of invert_picard and invert_window against the plain formulation of the
// same algorithm, written here as directly as it reads: F node by node through the dynamics'
// operator(), the quadrature weights computed again for every interval, each mode integrated
// segment by segment on a copy of its remainder. The two must agree to the bit on every node,
// in every update and in the iteration count.
#include <algorithm>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/preview_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
// The inversion layer's private pool of scratch buffers, tested here on its own.
#include "../core/src/inversion/scratch_buffers.hpp"

using namespace ctol;

namespace {

std::vector<double> weights_of(double mu, double h, int points, int j) {
  static constexpr double x[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                                  -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                                  0.7966664774136267,  0.9602898564975363};
  static constexpr double w[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                                  0.2223810344533745, 0.1012285362903763};
  std::vector<double> weights(static_cast<std::size_t>(points), 0.0);
  for (int q = 0; q < 8; ++q) {
    const double s = 0.5 * h * (x[q] + 1.0);
    const double kernel = std::exp(mu * (h - s)) * 0.5 * h * w[q];
    const double position = static_cast<double>(j) + s / h;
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

// w' = mu w + rho on the segment [first, last], entering at first (mu < 0) or last (mu > 0).
void mode_on_segment(double mu, const std::vector<double>& t, const std::vector<double>& rho,
                     std::size_t first, std::size_t last, int points, std::vector<double>& w) {
  const std::size_t n = last - first;
  const double h = (t[last] - t[first]) / static_cast<double>(n);
  const int p = std::min<int>(points, static_cast<int>(n) + 1);
  const bool forward = mu < 0.0;
  const double rate = forward ? mu : -mu;
  const double decay = std::exp(rate * h);
  std::vector<double> r(n + 1);
  for (std::size_t k = 0; k <= n; ++k) r[k] = rho[forward ? first + k : last - k];
  double value = forward ? w[first] : w[last];
  for (std::size_t k = 0; k < n; ++k) {
    const long start =
        std::clamp<long>(static_cast<long>(k) - (p / 2 - 1), 0, static_cast<long>(n) - (p - 1));
    const std::vector<double> weight =
        weights_of(rate, h, p, static_cast<int>(static_cast<long>(k) - start));
    double integral = 0.0;
    for (int i = 0; i < p; ++i) integral += weight[static_cast<std::size_t>(i)] * r[start + i];
    value = decay * value + (forward ? 1.0 : -1.0) * integral;
    w[forward ? first + k + 1 : last - k - 1] = value;
  }
}

struct Plain {
  std::vector<double> theta, theta_dot, right, left, updates;
};

void second_derivatives(const SaddleDynamics& d, const InversionGrid& grid, Plain& s) {
  const std::size_t n = grid.t.size();
  s.right.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.right[i] = d(s.theta[i], s.theta_dot[i], grid.t[i], +1);
  s.left = s.right;
  for (std::size_t k = 1; k + 1 < grid.knot_index.size(); ++k) {
    const std::size_t i = grid.knot_index[k];
    s.left[i] = d(s.theta[i], s.theta_dot[i], grid.t[i], -1);
  }
}

Plain plain_picard(const SaddleDynamics& d, const InversionGrid& grid, double stable_start,
                   const InversionOptions& o) {
  const std::size_t n = grid.t.size();
  const double ls = d.stable_eigenvalue(), lu = d.unstable_eigenvalue(), theta0 = d.trim_theta();
  const double inverse_gap = 1.0 / (lu - ls);
  Plain s{std::vector<double>(n, theta0), std::vector<double>(n, 0.0), {}, {}, {}};
  std::vector<double> rho(n), w_s(n), w_u(n);
  const std::vector<std::size_t>& knots = grid.knot_index;
  auto remainder = [&](std::size_t a, std::size_t b, double scale) {
    for (std::size_t i = a; i <= b; ++i) {
      const double F = i == b ? s.left[i] : s.right[i];
      rho[i] = scale * (F - d.a43() * (s.theta[i] - theta0) - d.a44() * s.theta_dot[i]);
    }
  };
  for (int iteration = 1; iteration <= o.max_iterations; ++iteration) {
    second_derivatives(d, grid, s);
    std::fill(w_s.begin(), w_s.end(), 0.0);
    std::fill(w_u.begin(), w_u.end(), 0.0);
    w_s.front() = stable_start;
    for (std::size_t k = 0; k + 1 < knots.size(); ++k) {
      remainder(knots[k], knots[k + 1], -inverse_gap);
      mode_on_segment(ls, grid.t, rho, knots[k], knots[k + 1], o.stencil_points, w_s);
    }
    for (std::size_t k = knots.size() - 1; k > 0; --k) {
      remainder(knots[k - 1], knots[k], inverse_gap);
      mode_on_segment(lu, grid.t, rho, knots[k - 1], knots[k], o.stencil_points, w_u);
    }
    double update = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const double theta = theta0 + w_s[i] + w_u[i];
      update = std::max(update, std::abs(theta - s.theta[i]));
      s.theta[i] = theta;
      s.theta_dot[i] = ls * w_s[i] + lu * w_u[i];
    }
    s.updates.push_back(update);
    if (update < o.tolerance_rad) break;
  }
  second_derivatives(d, grid, s);
  return s;
}

// Every node, to the bit (== on doubles), and the same updates.
void check_same(const BoundedSolution& fast, const Plain& plain) {
  REQUIRE(fast.history.size() == plain.updates.size());
  for (std::size_t k = 0; k < plain.updates.size(); ++k)
    CHECK(fast.history[k].update_rad == plain.updates[k]);
  REQUIRE(fast.theta.size() == plain.theta.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < plain.theta.size(); ++i) {
    if (fast.theta[i] != plain.theta[i] || fast.theta_dot[i] != plain.theta_dot[i] ||
        fast.theta_ddot_right[i] != plain.right[i] || fast.theta_ddot_left[i] != plain.left[i])
      ++differ;
  }
  CHECK(differ == 0);
}

}  // namespace

TEST_CASE("stable inversion: the NOE inversion equals the plain formulation bit for bit",
          "[stable_inversion]") {
  const auto command = std::make_shared<const NoeManeuver>();
  InversionOptions options;
  options.compute_residual = false;
  SECTION("the derived model, the default options") {
    const InternalDynamics d(scale(dc8_default()), command, 130.0);
    const BoundedSolution fast = invert_picard(d, options);
    check_same(fast, plain_picard(d, fast.grid, 0.0, options));
    CHECK(fast.history.size() == 6);
  }
  SECTION("a model with the printed slips of (13), a coarser grid and a 4-point stencil") {
    ScaledModel model = scale(dc8_default());
    model.slips.k2_13 = true;
    model.slips.thrust_13 = true;
    const InternalDynamics d(model, command, 130.0);
    options.step_s = 0.013;
    options.stencil_points = 4;
    const BoundedSolution fast = invert_picard(d, options);
    check_same(fast, plain_picard(d, fast.grid, 0.0, options));
  }
}

TEST_CASE("stable inversion: windows and short segments equal the plain formulation bit for bit",
          "[stable_inversion]") {
  const InternalDynamics d(scale(dc8_default()), std::make_shared<const NoeManeuver>(), 130.0);
  InversionOptions options;
  options.compute_residual = false;
  // A window over the end of the manoeuvre: its segment after t = 120 s has 3 intervals, fewer
  // than the stencil, and the stable mode enters at a value carried over.
  const BoundedSolution window = invert_window(d, 118.0, 2.03, 2.5e-3, options);
  REQUIRE(window.grid.knot_index.size() == 3);
  CHECK(window.grid.knot_index[2] - window.grid.knot_index[1] == 3);
  check_same(window, plain_picard(d, window.grid, 2.5e-3, options));
  // The linear saddle, through the default point-by-point evaluation.
  const LinearSaddle saddle(0.0227, 42.64, -2.13, [](double t) { return 0.8 * std::exp(-t * t); },
                            {-0.5, 0.0, 0.013, 4.0});
  const BoundedSolution linear = invert_picard(saddle, options);
  check_same(linear, plain_picard(saddle, linear.grid, 0.0, options));
}

namespace {

// The same result to the bit: grid, every array on every node, every update.
void check_identical(const BoundedSolution& a, const BoundedSolution& b) {
  REQUIRE(a.grid.t == b.grid.t);
  CHECK(a.grid.knot_index == b.grid.knot_index);
  CHECK(a.theta == b.theta);
  CHECK(a.theta_dot == b.theta_dot);
  CHECK(a.theta_ddot_left == b.theta_ddot_left);
  CHECK(a.theta_ddot_right == b.theta_ddot_right);
  REQUIRE(a.history.size() == b.history.size());
  for (std::size_t k = 0; k < a.history.size(); ++k) {
    CHECK(a.history[k].update_rad == b.history[k].update_rad);
    CHECK(a.history[k].residual_41 == b.history[k].residual_41);
  }
}

// `invert` run in a thread of its own, whose scratch pool is empty: a fresh run.
template <class Inversion>
BoundedSolution in_new_thread(const Inversion& invert) {
  BoundedSolution result;
  std::thread([&] { result = invert(); }).join();
  return result;
}

std::shared_ptr<const InternalDynamics> noe_dynamics(double duration_s) {
  return std::make_shared<const InternalDynamics>(
      scale(dc8_default()),
      std::make_shared<const NoeManeuver>(NoeParameters{.duration_s = duration_s}), 130.0);
}

}  // namespace

// The buffers an inversion keeps for the next one in its thread carry nothing over: after
// longer and shorter inversions, a failed one and a preview window, each result is the one a
// fresh thread computes.
TEST_CASE("stable inversion: inversions one after the other in a thread equal fresh runs",
          "[stable_inversion]") {
  const auto short_noe = noe_dynamics(60.0), long_noe = noe_dynamics(180.0);
  InversionOptions fine, coarse;
  fine.step_s = 0.007;
  coarse.step_s = 0.013;
  coarse.stencil_points = 4;
  const auto short_fine = [&] { return invert_picard(*short_noe, fine); };
  const auto long_coarse = [&] { return invert_picard(*long_noe, coarse); };
  const auto long_default = [&] { return invert_picard(*long_noe); };
  const auto window = [&] { return invert_window(*long_noe, 170.0, 20.0, 1e-3, coarse); };
  const BoundedSolution fresh_short = in_new_thread(short_fine);
  const BoundedSolution fresh_long = in_new_thread(long_coarse);
  const BoundedSolution fresh_default = in_new_thread(long_default);
  const BoundedSolution fresh_window = in_new_thread(window);
  REQUIRE(fresh_short.grid.t.size() != fresh_long.grid.t.size());
  REQUIRE(fresh_long.grid.t.size() != fresh_default.grid.t.size());

  const BoundedSolution first = long_default();  // the largest grid first: larger buffers kept
  check_identical(first, fresh_default);
  check_identical(short_fine(), fresh_short);
  check_identical(long_coarse(), fresh_long);
  // A failed inversion gives its buffers back in the middle of its iteration.
  const InternalDynamics too_aggressive(
      scale(dc8_default()),
      std::make_shared<const NoeManeuver>(NoeParameters{.height_m = 20000.0, .duration_s = 30.0}),
      130.0);
  CHECK_THROWS_AS(invert_picard(too_aggressive), InversionError);
  check_identical(window(), fresh_window);
  check_identical(short_fine(), fresh_short);
  check_identical(long_default(), fresh_default);
  // And the fresh runs are the plain formulation's.
  check_same(fresh_short, plain_picard(*short_noe, fresh_short.grid, 0.0, fine));
}

TEST_CASE("inversion scratch pool: storage given back serves the next request in its thread",
          "[stable_inversion]") {
  std::thread([] {
    std::vector<double> a = take_scratch<double>(5000);
    const double* storage = a.data();
    a.assign(5000, 1.0);
    give_back_scratch(a);
    CHECK(a.empty());
    CHECK(scratch_pool_contents().buffers == 1);
    CHECK(scratch_pool_contents().bytes == 5000 * sizeof(double));
    // Not for a request of less than half its size, nor for a larger one.
    CHECK(take_scratch<double>(2000).data() != storage);
    CHECK(take_scratch<double>(5001).data() != storage);
    // Given out empty, whatever it held.
    std::vector<double> b = take_scratch<double>(4000);
    CHECK(b.data() == storage);
    CHECK(b.empty());
    CHECK(b.capacity() >= 4000);
    CHECK(scratch_pool_contents().buffers == 0);
    give_back_scratch(b);
    // Another thread has a pool of its own.
    std::thread([] { CHECK(scratch_pool_contents().buffers == 0); }).join();
    // Small buffers are not kept.
    std::vector<int> small = take_scratch<int>(scratch_smallest_kept - 1);
    small.resize(10);
    give_back_scratch(small);
    CHECK(scratch_pool_contents().buffers == 1);
  }).join();
}

TEST_CASE("inversion scratch pool: what a thread keeps is bounded, the larger buffers first",
          "[stable_inversion]") {
  std::thread([] {
    const std::size_t large = scratch_kept_bytes / sizeof(double) / 4;  // a quarter of the bound
    for (int i = 0; i < 4; ++i) {
      std::vector<double> v = take_scratch<double>(large);
      v.resize(large);
      give_back_scratch(v);
    }
    // Four quarters: a fifth buffer would pass the bound; each is taken and given back in turn
    // above, so the pool holds one.
    CHECK(scratch_pool_contents().buffers == 1);
    std::vector<std::vector<double>> held;
    for (int i = 0; i < 5; ++i) held.push_back(take_scratch<double>(large));
    for (std::vector<double>& v : held) give_back_scratch(v);
    CHECK(scratch_pool_contents().buffers == 4);
    CHECK(scratch_pool_contents().bytes <= scratch_kept_bytes);
    // A smaller buffer does not displace them, a larger one displaces as many as it needs, and
    // a buffer above the bound is never kept.
    std::vector<double> small = take_scratch<double>(1000);
    give_back_scratch(small);
    CHECK(scratch_pool_contents().buffers == 4);
    std::vector<double> larger = take_scratch<double>(large + large / 2);
    give_back_scratch(larger);
    CHECK(scratch_pool_contents().buffers == 3);
    CHECK(scratch_pool_contents().bytes == (3 * large + large / 2) * sizeof(double));
    std::vector<double> huge = take_scratch<double>(scratch_kept_bytes / sizeof(double) + 1);
    give_back_scratch(huge);
    CHECK(scratch_pool_contents().buffers == 3);
  }).join();
}

TEST_CASE("inversion scratch pool: an inversion takes back what the one before kept",
          "[stable_inversion]") {
  std::thread([] {
    const InternalDynamics d(scale(dc8_default()), std::make_shared<const NoeManeuver>(), 130.0);
    const BoundedSolution first = invert_picard(d);
    const ScratchPoolContents kept = scratch_pool_contents();
    // The prepared points, both modes, their remainders and quadratures: about a dozen arrays
    // of the grid's size.
    CHECK(kept.buffers >= 10);
    CHECK(kept.bytes >= 10 * first.grid.t.size() * sizeof(int));
    CHECK(kept.bytes <= 16 * first.grid.t.size() * sizeof(double));
    const BoundedSolution second = invert_picard(d);
    CHECK(scratch_pool_contents().buffers == kept.buffers);
    CHECK(scratch_pool_contents().bytes == kept.bytes);
  }).join();
}
