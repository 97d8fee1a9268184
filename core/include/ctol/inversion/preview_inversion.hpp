// Preview-limited stable inversion (Zou and Devasia 1999, for the internal dynamics (40)-(42)):
// a feedforward theta*(t) that uses only the command over [t, t + Tp]. On a receding window,
// recomputed every `interval_s`, the bounded solution of theta'' = F(theta, theta', t) with the
// stable mode carried forward from the window before and no unstable mode at the window's end
// (docs/theory.md says why). As Tp grows it tends to the noncausal solution of invert_picard,
// the error falling as exp(-unstable_eigenvalue Tp).
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

// The saddle's modal coordinates of a pitch state: theta - trim = stable + unstable,
// theta' = ls stable + lu unstable.
struct SaddleModes {
  double stable = 0.0;
  double unstable = 0.0;
};
SaddleModes saddle_modes(const SaddleDynamics& dynamics, double theta, double theta_dot);

// One window: the bounded solution on [start_s, start_s + preview_s] (grid of make_inversion_grid
// with the dynamics' breakpoints inside as knots) whose stable mode at start_s is
// `stable_start` and whose unstable mode at the end is zero: the end lies on the stable
// manifold of the trim, linearised, which is where the noncausal solution is as t -> +inf.
// F is evaluated only inside the window. Picard as invert_picard (options.step_s,
// tolerance_rad, max_iterations, stencil_points, compute_residual), from trim or, when given,
// from what `first_iterate` sets. theta'' on the nodes up to the first at or after
// `second_derivatives_until_s` only (nodes_until), its arrays that long, when that is fewer
// than all. InversionError when it fails, InputError for a window that is not positive.
BoundedSolution invert_window(
    const SaddleDynamics& dynamics, double start_s, double preview_s, double stable_start,
    const InversionOptions& options = {}, const FirstIterate& first_iterate = {},
    double second_derivatives_until_s = std::numeric_limits<double>::infinity());

// How many of the increasing `nodes` there are up to the first at or after `until` (at least
// two, at most all).
std::size_t nodes_until(const std::vector<double>& nodes, double until);

// How theta* blends the windows (PreviewPitchReference): the two latest, or the six latest with
// B-spline weights; automatic: six where Tp >= kMinWindowsForSmoothBlend intervals, else two.
enum class PreviewBlend { automatic, two_windows, six_windows };
inline constexpr double kMinWindowsForSmoothBlend = 64.0;

struct PreviewOptions {
  double preview_s = 2.0;    // Tp: how far ahead the command is known
  double interval_s = 0.02;  // windows start at k * interval_s; at most preview_s / 2
  PreviewBlend blend = PreviewBlend::automatic;
  InversionOptions inversion{.compute_residual = false};  // of each window
};

// The ranges of the options. The shortest recompute interval, 1 ms, is a twentieth of the default
// 0.02 s (which every study and scenario uses, min(0.02 s, Tp / 2) with Tp >= 0.05 s) and a tenth
// of the inversion grid's 0.01 s step, the finest the windows resolve the command on; the
// shortest preview holds two of them (interval <= Tp / 2).
inline constexpr double kMinPreviewIntervalS = 1e-3;
inline constexpr double kMinPreviewS = 2.0 * kMinPreviewIntervalS;
inline constexpr double kMaxPreviewS = 1e3;
// At most this many windows (under 1 KB each, kept for the run): the default interval holds
// for a span of 2e4 s, past the longest run duration (1e4 s) and the longest preview (1e3 s).
inline constexpr std::size_t kMaxPreviewWindows = 1'000'000;

// The blend the options choose, never automatic. The two-window blend switches from W_k-1 to W_k
// over one interval; windows that drift from one to the next by delta make it a ripple of the
// interval's period whose n-th derivative is of order delta / interval^n, which an integrator
// resolves with some ten steps an interval. The B-spline blend of six windows follows the drift
// smoothly and lags by 2.5 intervals, which shortens the preview the reference uses by about 2
// intervals: the automatic choice takes it where that is a small part of the preview, Tp >=
// kMinWindowsForSmoothBlend intervals (from Tp 1.28 s at the default 0.02 s).
PreviewBlend preview_blend(const PreviewOptions& options);
// How many windows a blend holds (two or six; the automatic choice made first).
long blended_windows(PreviewBlend blend);
// "automatic", "two_windows", "six_windows"; UnknownNameError naming them for another text.
const char* to_string(PreviewBlend blend);
std::vector<std::string> preview_blend_names();
PreviewBlend preview_blend_from_string(std::string_view text);

// theta*(t) from the windows W_k on [t_k, t_k + Tp], t_k = k * interval, on [t_k, t_k+1) with
// u = (t - t_k) / interval: with two windows the blend (1 - s) W_k-1 + s W_k, s the quintic
// smoothstep of u; with six, sum_i N_i(u) W_k-5+i, N_i the uniform quintic B-spline basis. Either
// way theta* is C2 between the command's breakpoints (C4 in the weights with six) and uses at t
// only the command up to t_k + Tp <= t + Tp. W_k starts with the stable mode of W_k-1 at t_k
// (the two-window blend there), and its Picard iteration from the windows before it: node by
// node relative to the window's start, 3 W_k-1 - 3 W_k-2 + W_k-3 where their nodes match it (no
// breakpoint entering or leaving), else W_k-1 at the same times. On the NOE most windows then
// stop after one pass, at the same tolerance (from trim they take four to six). A window whose
// grid is a slice of one grid for all windows, to within 1e-9 of a step (an interval of whole
// grid steps, breakpoints on the same lattice), takes the slice's nodes and F's terms that depend
// on t alone from it, computed once per node. The first window is the last one that still sees
// level flight only (trim before it); windows stop once the manoeuvre has ended and the stable
// mode has decayed by the truncation tolerance (choose_horizon), trim after. All windows are
// computed in the constructor and only their first 2 or 6 intervals kept, so at() is two or six
// quintic Hermite evaluations. Deterministic: a pure function of the dynamics and options. The
// constructor refuses options out of range, and more windows than kMaxPreviewWindows, before it
// computes any (preview_window_count).
class PreviewPitchReference final : public PitchReference {
 public:
  PreviewPitchReference(const SaddleDynamics& dynamics, const PreviewOptions& options);
  PitchReferencePoint at(double t) const override;
  nlohmann::json describe() const override;

  const PreviewOptions& options() const { return options_; }
  PreviewBlend blend() const { return blend_; }
  std::size_t windows() const { return windows_.size(); }
  double first_window_s() const { return start_s(first_); }
  int max_iterations() const { return max_iterations_; }       // of the windows' Picard iterations
  long total_iterations() const { return total_iterations_; }  // the windows' passes in all

 private:
  double start_s(long k) const { return static_cast<double>(k) * options_.interval_s; }
  // W_k at t (trim outside the windows computed).
  PitchReferencePoint window_at(long k, double t) const;
  // The blend at t in [t_k, t_k+1), u = (t - t_k) / interval.
  PitchReferencePoint two_window_blend(long k, double u, double t) const;
  PitchReferencePoint six_window_blend(long k, double u, double t) const;

  PreviewOptions options_;
  PreviewBlend blend_ = PreviewBlend::two_windows;
  double trim_theta_ = 0.0;
  long first_ = 0;  // index k of windows_[0]
  std::vector<BoundedPitchReference> windows_;
  int max_iterations_ = 0;
  long total_iterations_ = 0;
};

// The options checked: ParameterError naming "preview_s" unless it is in [kMinPreviewS,
// kMaxPreviewS], "recompute_interval_s" unless it is in [kMinPreviewIntervalS, preview_s / 2], or
// "blend" for six windows with a preview under 6 intervals (the oldest would end before t).
void check_preview_options(const PreviewOptions& options);

// The windows a PreviewPitchReference of `dynamics` with `options` computes, from the sizes alone
// (0 without a manoeuvre): the options checked as above, then ParameterError naming
// "recompute_interval_s" (with the shortest interval that would do) when they are more than
// kMaxPreviewWindows, InputError when the manoeuvre's times are not finite.
std::size_t preview_window_count(const SaddleDynamics& dynamics, const PreviewOptions& options);

}  // namespace ctol
