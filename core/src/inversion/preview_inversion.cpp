#include "ctol/inversion/preview_inversion.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <functional>
#include <span>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/enum_names.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "picard_on_grid.hpp"

namespace ctol {

SaddleModes saddle_modes(const SaddleDynamics& d, double theta, double theta_dot) {
  const double ls = d.stable_eigenvalue(), lu = d.unstable_eigenvalue();
  const double deviation = theta - d.trim_theta();
  return {(lu * deviation - theta_dot) / (lu - ls), (theta_dot - ls * deviation) / (lu - ls)};
}

std::size_t nodes_until(const std::vector<double>& nodes, double until) {
  std::size_t keep = 1;
  while (keep + 1 < nodes.size() && nodes[keep] < until) ++keep;
  return std::min(keep + 1, nodes.size());
}

namespace {

// The window [start_s, start_s + preview_s] on its grid, or on the slice of `shared`'s grid that
// is that grid node for node where there is one (SharedGridPoints::match).
BoundedSolution solve_window(const SaddleDynamics& d, double start_s, double preview_s,
                             double stable_start, const InversionOptions& options,
                             const FirstIterate& first_iterate, double second_derivatives_until_s,
                             SharedGridPoints* shared) {
  if (!std::isfinite(start_s) || !(preview_s > 0.0) || !std::isfinite(preview_s) ||
      !std::isfinite(stable_start)) {
    throw InputError(fmt::format(
        "preview window: need a finite start, a preview > 0 and a finite stable mode (got {}, {}, "
        "{})",
        start_s, preview_s, stable_start));
  }
  InversionGrid grid =
      make_inversion_grid(start_s, start_s + preview_s, d.breakpoints(), options.step_s);
  PicardWindow window{.first_iterate = first_iterate,
                      .second_derivative_nodes = nodes_until(grid.t, second_derivatives_until_s)};
  if (shared) {
    if (const std::optional<std::size_t> offset = shared->match(grid)) {
      window.shared = shared;
      window.offset = *offset;
    }
  }
  BoundedSolution solution = picard_on_grid(d, std::move(grid), stable_start, options, window);
  solution.method = "picard_window";
  return solution;
}

}  // namespace

BoundedSolution invert_window(const SaddleDynamics& d, double start_s, double preview_s,
                              double stable_start, const InversionOptions& options,
                              const FirstIterate& first_iterate,
                              double second_derivatives_until_s) {
  return solve_window(d, start_s, preview_s, stable_start, options, first_iterate,
                      second_derivatives_until_s, nullptr);
}

void check_preview_options(const PreviewOptions& o) {
  if (!(o.preview_s >= kMinPreviewS && o.preview_s <= kMaxPreviewS)) {
    throw ParameterError("preview_s", fmt::format("{} s is out of range: must be from {} s to {} s",
                                                  o.preview_s, kMinPreviewS, kMaxPreviewS));
  }
  if (!(o.interval_s >= kMinPreviewIntervalS && o.interval_s <= 0.5 * o.preview_s)) {
    throw ParameterError(
        "recompute_interval_s",
        fmt::format("{} s is out of range: must be from {} s to half the preview ({} s): the blend "
                    "of two windows needs each to reach 2 intervals ahead",
                    o.interval_s, kMinPreviewIntervalS, 0.5 * o.preview_s));
  }
  if (o.blend == PreviewBlend::six_windows && !(o.preview_s >= 6.0 * o.interval_s)) {
    throw ParameterError(
        "blend",
        fmt::format("six_windows needs a preview of at least 6 recompute intervals ({} s), not "
                    "{} s: the oldest window of the blend would end before the time it serves",
                    6.0 * o.interval_s, o.preview_s));
  }
}

namespace {

// The indices k of the first and the last window (start k * interval): the last one that sees
// level flight only, and the first after which the stable mode has decayed below the truncation
// tolerance. Checked as preview_window_count says, before any index is made an integer.
struct WindowRange {
  long first = 0, last = -1;
};

WindowRange window_range(const SaddleDynamics& d, const PreviewOptions& o) {
  check_preview_options(o);
  const std::vector<double> breaks = d.breakpoints();
  if (breaks.empty()) return {};  // no manoeuvre: trim throughout
  const double dt = o.interval_s;
  const double from = std::floor((breaks.front() - o.preview_s) / dt);
  const double to =
      std::ceil((breaks.back() + choose_horizon(d, o.inversion.truncation_tolerance).after_s) / dt);
  constexpr double kExactIndex = 9007199254740992.0;  // 2^53: every index exact, as a double too
  if (!(std::abs(from) < kExactIndex && std::abs(to) < kExactIndex)) {
    throw InputError(
        fmt::format("preview inversion: the manoeuvre's times {} s to {} s are too far "
                    "from t = 0 for windows every {} s",
                    breaks.front(), breaks.back(), dt));
  }
  const double count = to - from + 1.0;
  if (count > static_cast<double>(kMaxPreviewWindows)) {
    const double span = (to - from) * dt;
    // The shortest interval that does, rounded up to 3 digits.
    const double needed = span / static_cast<double>(kMaxPreviewWindows - 2);
    const double digit = std::pow(10.0, std::floor(std::log10(needed)) - 2.0);
    throw ParameterError(
        "recompute_interval_s",
        fmt::format("{} s gives {:.0f} windows over the {:g} s from the first to the last, and the "
                    "inversion computes at most {} windows: an interval of at least {:g} s",
                    dt, count, span, kMaxPreviewWindows, std::ceil(needed / digit) * digit));
  }
  return {static_cast<long>(from), static_cast<long>(to)};
}

// theta and theta' of `from` at the nodes `grid`: its node values where a node is one of its
// nodes, linear between its nodes elsewhere, its end values past its ends.
void values_at(const BoundedSolution& from, const std::vector<double>& grid,
               std::span<double> theta, std::span<double> theta_dot) {
  const std::vector<double>& t = from.grid.t;
  std::size_t j = 0;  // both grids ascend: one walk through `from`
  for (std::size_t i = 0; i < grid.size(); ++i) {
    while (j < t.size() && t[j] < grid[i]) ++j;
    if (j < t.size() && t[j] == grid[i]) {
      theta[i] = from.theta[j];
      theta_dot[i] = from.theta_dot[j];
    } else if (j == 0 || j == t.size()) {
      const std::size_t end = j == 0 ? 0 : t.size() - 1;
      theta[i] = from.theta[end];
      theta_dot[i] = from.theta_dot[end];
    } else {
      const double u = (grid[i] - t[j - 1]) / (t[j] - t[j - 1]);
      theta[i] = (1.0 - u) * from.theta[j - 1] + u * from.theta[j];
      theta_dot[i] = (1.0 - u) * from.theta_dot[j - 1] + u * from.theta_dot[j];
    }
  }
}

// The first iterate of each window from the windows before it. Where no breakpoint enters or
// leaves, consecutive windows have the same nodes relative to their starts, and the solution at
// a relative node changes smoothly from one window to the next: extrapolated from the last three
// windows, quadratic in k, it is much nearer the window's solution than the last window at the
// same times, whose end is held on the stable manifold where the new window's is free.
// Elsewhere, the last window at the same times (values_at).
class WindowPredictor {
 public:
  void keep(BoundedSolution window) {
    if (kept_.size() == kKept) kept_.pop_back();
    kept_.push_front(std::move(window));
  }
  void operator()(const InversionGrid& grid, std::span<double> theta,
                  std::span<double> theta_dot) const {
    if (kept_.empty()) return;
    const auto same_nodes = [&grid](const BoundedSolution& w) {
      return w.grid.t.size() == grid.t.size() && w.grid.knot_index == grid.knot_index;
    };
    if (kept_.size() < kKept || !std::all_of(kept_.begin(), kept_.end(), same_nodes)) {
      values_at(kept_.front(), grid.t, theta, theta_dot);
      return;
    }
    const BoundedSolution &a = kept_[0], &b = kept_[1], &c = kept_[2];
    for (std::size_t j = 0; j < grid.t.size(); ++j) {
      theta[j] = 3.0 * (a.theta[j] - b.theta[j]) + c.theta[j];
      theta_dot[j] = 3.0 * (a.theta_dot[j] - b.theta_dot[j]) + c.theta_dot[j];
    }
  }

 private:
  static constexpr std::size_t kKept = 3;
  std::deque<BoundedSolution> kept_;  // the latest first
};

// One grid for all windows, from the first one's start to the last one's end, with the
// breakpoints as knots: where the windows start on its nodes (an interval that is a whole number
// of grid steps, breakpoints on the same lattice) each window's grid is a slice of it, and the
// command's path is computed once per node instead of once per window that holds the node. None
// where it would have more than kMaxSharedNodes nodes (about 80 bytes each: at 0.01 s, 1e4 s of
// windows).
constexpr double kMaxSharedNodes = 1e6;

std::optional<SharedGridPoints> shared_grid(const SaddleDynamics& d, const PreviewOptions& o,
                                            const WindowRange& range) {
  const double start = static_cast<double>(range.first) * o.interval_s;
  const double end = static_cast<double>(range.last) * o.interval_s + o.preview_s;
  if (!((end - start) / o.inversion.step_s <= kMaxSharedNodes)) return std::nullopt;
  return std::optional<SharedGridPoints>(
      std::in_place, d, make_inversion_grid(start, end, d.breakpoints(), o.inversion.step_s));
}

// The nodes of `s` up to the first at or after `until` (nodes_until): what the blend needs.
BoundedSolution first_part(BoundedSolution s, double until) {
  const std::size_t n = nodes_until(s.grid.t, until);
  std::erase_if(s.grid.knot_index, [n](std::size_t i) { return i >= n; });
  s.grid.knot_index.push_back(n - 1);
  for (std::vector<double>* v :
       {&s.grid.t, &s.theta, &s.theta_dot, &s.theta_ddot_left, &s.theta_ddot_right}) {
    v->resize(n);
    v->shrink_to_fit();  // every window is kept for the run: only what the blend reads
  }
  s.grid.knot_index.shrink_to_fit();
  s.history.clear();  // read once, for max_iterations
  s.history.shrink_to_fit();
  return s;
}

}  // namespace

PreviewBlend preview_blend(const PreviewOptions& options) {
  if (options.blend != PreviewBlend::automatic) return options.blend;
  return options.preview_s >= kMinWindowsForSmoothBlend * options.interval_s
             ? PreviewBlend::six_windows
             : PreviewBlend::two_windows;
}

long blended_windows(PreviewBlend blend) {
  return blend == PreviewBlend::six_windows ? 6 : 2;
}

namespace {
constexpr EnumNames<PreviewBlend, 3> kPreviewBlendNames{{
    {PreviewBlend::automatic, "automatic"},
    {PreviewBlend::two_windows, "two_windows"},
    {PreviewBlend::six_windows, "six_windows"},
}};
}  // namespace

const char* to_string(PreviewBlend blend) {
  return enum_name(kPreviewBlendNames, blend);
}

std::vector<std::string> preview_blend_names() {
  return enum_name_list(kPreviewBlendNames);
}

PreviewBlend preview_blend_from_string(std::string_view text) {
  return enum_from_name(kPreviewBlendNames, text, "preview blend");
}

std::size_t preview_window_count(const SaddleDynamics& d, const PreviewOptions& options) {
  const WindowRange range = window_range(d, options);
  return static_cast<std::size_t>(range.last - range.first + 1);
}

PreviewPitchReference::PreviewPitchReference(const SaddleDynamics& d, const PreviewOptions& options)
    : options_(options), blend_(preview_blend(options)), trim_theta_(d.trim_theta()) {
  const WindowRange range = window_range(d, options_);
  if (range.last < range.first) return;  // no manoeuvre: trim throughout
  first_ = range.first;
  windows_.reserve(static_cast<std::size_t>(range.last - range.first + 1));
  WindowPredictor predictor;  // the windows before, whole
  std::optional<SharedGridPoints> shared = shared_grid(d, options_, range);
  for (long k = first_; k <= range.last; ++k) {
    const double t = start_s(k);
    double stable = 0.0;
    if (k > first_) {
      const PitchReferencePoint p = window_at(k - 1, t);
      stable = saddle_modes(d, p.theta, p.theta_dot).stable;
    }
    const double kept_until = start_s(k + blended_windows(blend_));
    BoundedSolution w = solve_window(d, t, options_.preview_s, stable, options_.inversion,
                                     std::cref(predictor), kept_until, shared ? &*shared : nullptr);
    max_iterations_ = std::max(max_iterations_, static_cast<int>(w.history.size()));
    total_iterations_ += static_cast<long>(w.history.size());
    windows_.emplace_back(first_part(w, kept_until));
    predictor.keep(std::move(w));
  }
}

PitchReferencePoint PreviewPitchReference::window_at(long k, double t) const {
  if (k < first_ || k >= first_ + static_cast<long>(windows_.size())) return {trim_theta_, 0.0};
  return windows_[static_cast<std::size_t>(k - first_)].at(t);
}

PitchReferencePoint PreviewPitchReference::two_window_blend(long k, double u, double t) const {
  const double s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
  const double s_dot = 30.0 * u * u * (1.0 - u) * (1.0 - u) / options_.interval_s;
  const PitchReferencePoint before = window_at(k - 1, t), now = window_at(k, t);
  return {(1.0 - s) * before.theta + s * now.theta,
          (1.0 - s) * before.theta_dot + s * now.theta_dot + s_dot * (now.theta - before.theta)};
}

namespace {

// The uniform quintic B-spline basis on u in [0, 1) and its derivative in u: weight i multiplies
// the i-th of six consecutive windows. A partition of unity that reproduces a linear sequence.
struct QuinticSplineWeights {
  double value[6], derivative[6];
};

QuinticSplineWeights quintic_spline_weights(double u) {
  const double u2 = u * u, u3 = u2 * u, u4 = u3 * u, u5 = u4 * u, v = 1.0 - u;
  return {{v * v * v * v * v / 120.0,
           (5.0 * u5 - 20.0 * u4 + 20.0 * u3 + 20.0 * u2 - 50.0 * u + 26.0) / 120.0,
           (-10.0 * u5 + 30.0 * u4 - 60.0 * u2 + 66.0) / 120.0,
           (10.0 * u5 - 20.0 * u4 - 20.0 * u3 + 20.0 * u2 + 50.0 * u + 26.0) / 120.0,
           (-5.0 * u5 + 5.0 * u4 + 10.0 * u3 + 10.0 * u2 + 5.0 * u + 1.0) / 120.0, u5 / 120.0},
          {-v * v * v * v / 24.0, (25.0 * u4 - 80.0 * u3 + 60.0 * u2 + 40.0 * u - 50.0) / 120.0,
           (-50.0 * u4 + 120.0 * u3 - 120.0 * u) / 120.0,
           (50.0 * u4 - 80.0 * u3 - 60.0 * u2 + 40.0 * u + 50.0) / 120.0,
           (-25.0 * u4 + 20.0 * u3 + 30.0 * u2 + 20.0 * u + 5.0) / 120.0, u4 / 24.0}};
}

}  // namespace

PitchReferencePoint PreviewPitchReference::six_window_blend(long k, double u, double t) const {
  const QuinticSplineWeights w = quintic_spline_weights(u);
  PitchReferencePoint blend{0.0, 0.0};
  for (long i = 0; i < 6; ++i) {
    const PitchReferencePoint p = window_at(k - 5 + i, t);
    blend.theta += w.value[i] * p.theta;
    blend.theta_dot += w.value[i] * p.theta_dot + w.derivative[i] / options_.interval_s * p.theta;
  }
  return blend;
}

PitchReferencePoint PreviewPitchReference::at(double t) const {
  const long end = first_ + static_cast<long>(windows_.size());  // one past the last window
  const long held = blended_windows(blend_);
  if (windows_.empty() || !(t >= start_s(first_)) || t >= start_s(end + held - 1)) {
    return {trim_theta_, 0.0};
  }
  // The interval [t_k, t_k+1) that holds t, k = floor(t / interval) made exact.
  auto k = static_cast<long>(std::floor(t / options_.interval_s));
  while (k > first_ && start_s(k) > t) --k;
  while (start_s(k + 1) <= t) ++k;
  const double u = (t - start_s(k)) / options_.interval_s;
  return blend_ == PreviewBlend::six_windows ? six_window_blend(k, u, t)
                                             : two_window_blend(k, u, t);
}

nlohmann::json PreviewPitchReference::describe() const {
  return {{"type", "preview_stable_inversion"},
          {"preview_s", options_.preview_s},
          {"recompute_interval_s", options_.interval_s},
          {"grid_step_s", options_.inversion.step_s},
          {"windows", windows_.size()},
          {"blend", to_string(blend_)},
          {"blended_windows", blended_windows(blend_)},
          {"first_window_s", start_s(first_)},
          {"max_picard_iterations", max_iterations_},
          {"picard_iterations", total_iterations_}};
}

}  // namespace ctol
