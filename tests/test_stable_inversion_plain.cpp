// The Picard iteration of invert_picard and invert_window against the plain formulation of the
// same algorithm, written here as directly as it reads: F node by node through the dynamics'
// operator(), the quadrature weights computed again for every interval, each mode integrated
// segment by segment on a copy of its remainder. The two must agree to the bit on every node,
// in every update and in the iteration count.
#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/errors.hpp"
#include "ctol/preview_inversion.hpp"
#include "ctol/stable_inversion.hpp"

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
