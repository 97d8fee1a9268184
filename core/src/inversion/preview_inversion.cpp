#include "ctol/inversion/preview_inversion.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "picard_on_grid.hpp"

namespace ctol {

SaddleModes saddle_modes(const SaddleDynamics& d, double theta, double theta_dot) {
  const double ls = d.stable_eigenvalue(), lu = d.unstable_eigenvalue();
  const double deviation = theta - d.trim_theta();
  return {(lu * deviation - theta_dot) / (lu - ls), (theta_dot - ls * deviation) / (lu - ls)};
}

BoundedSolution invert_window(const SaddleDynamics& d, double start_s, double preview_s,
                              double stable_start, const InversionOptions& options) {
  if (!std::isfinite(start_s) || !(preview_s > 0.0) || !std::isfinite(preview_s) ||
      !std::isfinite(stable_start)) {
    throw InputError(fmt::format(
        "preview window: need a finite start, a preview > 0 and a finite stable mode (got {}, {}, "
        "{})",
        start_s, preview_s, stable_start));
  }
  BoundedSolution solution = picard_on_grid(
      d, make_inversion_grid(start_s, start_s + preview_s, d.breakpoints(), options.step_s),
      stable_start, options);
  solution.method = "picard_window";
  return solution;
}

void check_preview_options(const PreviewOptions& o) {
  if (!(o.preview_s > 0.0) || !std::isfinite(o.preview_s) || !(o.interval_s > 0.0) ||
      !(o.interval_s <= 0.5 * o.preview_s)) {
    throw InputError(fmt::format(
        "preview inversion: need a preview > 0 and 0 < recompute interval <= preview / 2 (got "
        "preview {} s, interval {} s)",
        o.preview_s, o.interval_s));
  }
}

namespace {

// The nodes of `s` up to the first at or after `until` (at least two): what the blend needs.
BoundedSolution first_part(BoundedSolution s, double until) {
  std::size_t keep = 1;
  while (keep + 1 < s.grid.t.size() && s.grid.t[keep] < until) ++keep;
  const std::size_t n = keep + 1;
  s.grid.t.resize(n);
  std::erase_if(s.grid.knot_index, [n](std::size_t i) { return i >= n; });
  s.grid.knot_index.push_back(n - 1);
  for (std::vector<double>* v : {&s.theta, &s.theta_dot, &s.theta_ddot_left, &s.theta_ddot_right})
    v->resize(n);
  return s;
}

}  // namespace

PreviewPitchReference::PreviewPitchReference(const SaddleDynamics& d, const PreviewOptions& options)
    : options_(options), trim_theta_(d.trim_theta()) {
  check_preview_options(options_);
  const std::vector<double> breaks = d.breakpoints();
  if (breaks.empty()) return;  // no manoeuvre: trim throughout
  const double dt = options_.interval_s;
  // The last window that sees level flight only, and the first after which the stable mode has
  // decayed below the truncation tolerance.
  first_ = static_cast<long>(std::floor((breaks.front() - options_.preview_s) / dt));
  const double after = choose_horizon(d, options_.inversion.truncation_tolerance).after_s;
  const long last = static_cast<long>(std::ceil((breaks.back() + after) / dt));
  windows_.reserve(static_cast<std::size_t>(last - first_ + 1));
  for (long k = first_; k <= last; ++k) {
    const double t = start_s(k);
    double stable = 0.0;
    if (k > first_) {
      const PitchReferencePoint p = window_at(k - 1, t);
      stable = saddle_modes(d, p.theta, p.theta_dot).stable;
    }
    BoundedSolution w = invert_window(d, t, options_.preview_s, stable, options_.inversion);
    max_iterations_ = std::max(max_iterations_, static_cast<int>(w.history.size()));
    windows_.emplace_back(first_part(std::move(w), start_s(k + 2)));
  }
}

PitchReferencePoint PreviewPitchReference::window_at(long k, double t) const {
  if (k < first_ || k >= first_ + static_cast<long>(windows_.size())) return {trim_theta_, 0.0};
  return windows_[static_cast<std::size_t>(k - first_)].at(t);
}

PitchReferencePoint PreviewPitchReference::at(double t) const {
  const long end = first_ + static_cast<long>(windows_.size());  // one past the last window
  if (windows_.empty() || !(t >= start_s(first_)) || t >= start_s(end + 1)) {
    return {trim_theta_, 0.0};
  }
  // The interval [t_k, t_k+1) that holds t, k = floor(t / interval) made exact.
  auto k = static_cast<long>(std::floor(t / options_.interval_s));
  while (k > first_ && start_s(k) > t) --k;
  while (start_s(k + 1) <= t) ++k;
  const double u = (t - start_s(k)) / options_.interval_s;
  const double s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  const double s_dot = 30.0 * u * u * (1.0 - u) * (1.0 - u) / options_.interval_s;
  const PitchReferencePoint before = window_at(k - 1, t), now = window_at(k, t);
  return {(1.0 - s) * before.theta + s * now.theta,
          (1.0 - s) * before.theta_dot + s * now.theta_dot + s_dot * (now.theta - before.theta)};
}

nlohmann::json PreviewPitchReference::describe() const {
  return {{"type", "preview_stable_inversion"},
          {"preview_s", options_.preview_s},
          {"recompute_interval_s", options_.interval_s},
          {"grid_step_s", options_.inversion.step_s},
          {"windows", windows_.size()},
          {"first_window_s", start_s(first_)},
          {"max_picard_iterations", max_iterations_}};
}

}  // namespace ctol
