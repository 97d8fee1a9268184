// Preview-limited stable inversion: the window's boundary conditions, its convergence to the
// noncausal solution at the saddle's rate, the receding reference's causality, the preview
// controller's parameters; and picard_then_collocation where Picard fails and where it does not.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/inversion/preview_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/studies/envelope_study.hpp"

#include "../core/src/inversion/picard_on_grid.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

// The DC-8's saddle at 130 m/s (a43, a44 of `model`): eigenvalues about -7.68 and 5.55 1/s.
constexpr double kA43 = 42.64, kA44 = -2.1342, kTrim = 0.0227;

// A smooth forcing on [0, 2 pi], zero outside.
double bump(double t) {
  return t >= 0.0 && t < 2.0 * std::numbers::pi ? 0.5 * (1.0 - std::cos(t)) : 0.0;
}

LinearSaddle linear_saddle(std::function<double(double)> forcing) {
  return LinearSaddle(kTrim, kA43, kA44, std::move(forcing), {0.0, 2.0 * std::numbers::pi});
}

std::shared_ptr<const Command> paper_noe() {
  return std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = 130.0});
}

}  // namespace

TEST_CASE("preview window: stable mode given at its start, no unstable mode at its end",
          "[preview]") {
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const double stable_start = 2e-3;
  const BoundedSolution w = invert_window(dynamics, 10.0, 1.5, stable_start);
  CHECK(w.grid.t.front() == 10.0);
  CHECK(w.grid.t.back() == Approx(11.5).epsilon(1e-15));
  const SaddleModes start = saddle_modes(dynamics, w.theta.front(), w.theta_dot.front());
  const SaddleModes end = saddle_modes(dynamics, w.theta.back(), w.theta_dot.back());
  CHECK(std::abs(start.stable - stable_start) < 1e-15);
  CHECK(std::abs(end.unstable) < 1e-15);
  CHECK(std::abs(end.stable) > 1e-4);  // the end is on the stable side, not at trim
  CHECK_THROWS_AS(invert_window(dynamics, 10.0, 0.0, 0.0), InputError);
}

TEST_CASE(
    "preview window: on a linear saddle the error is exp(-lu Tp) times the truncated "
    "unstable mode",
    "[preview]") {
  // The window differs from the noncausal solution only by the unstable mode it drops at its
  // end, w_u*(t0 + Tp), carried back to t0: delta theta(t0) = -exp(-lu Tp) w_u*(t0 + Tp).
  const LinearSaddle saddle = linear_saddle(bump);
  const BoundedPitchReference noncausal(invert_picard(saddle));
  const double t0 = 1.0, lu = saddle.unstable_eigenvalue();
  for (const double tp : {0.3, 0.6, 1.0, 1.5}) {
    const PitchReferencePoint at_start = noncausal.at(t0);
    const PitchReferencePoint at_end = noncausal.at(t0 + tp);
    const double stable = saddle_modes(saddle, at_start.theta, at_start.theta_dot).stable;
    const double truncated = saddle_modes(saddle, at_end.theta, at_end.theta_dot).unstable;
    const BoundedSolution w = invert_window(saddle, t0, tp, stable);
    const double predicted = -std::exp(-lu * tp) * truncated;
    const double measured = w.theta.front() - at_start.theta;
    INFO("Tp " << tp << " predicted " << predicted << " measured " << measured);
    CHECK(std::abs(predicted) > 1e-7);
    CHECK(std::abs(measured - predicted) < 1e-4 * std::abs(predicted) + 1e-12);
  }
}

TEST_CASE("preview window: along the NOE the error falls at the saddle's rate", "[preview]") {
  // Along the command the linearisation is not trim's, so the rate is the saddle's only to
  // within how far the state is from trim; 20 % on lu over 1 s of preview.
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const BoundedPitchReference noncausal(invert_picard(dynamics));
  const double t0 = 30.0, lu = dynamics.unstable_eigenvalue();
  std::vector<double> errors;
  const std::vector<double> previews = {0.5, 1.0, 1.5, 2.0};
  for (const double tp : previews) {
    const PitchReferencePoint p = noncausal.at(t0);
    const BoundedSolution w =
        invert_window(dynamics, t0, tp, saddle_modes(dynamics, p.theta, p.theta_dot).stable);
    errors.push_back(std::abs(w.theta.front() - p.theta));
  }
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double rate = std::log(errors[i - 1] / errors[i]) / (previews[i] - previews[i - 1]);
    INFO("Tp " << previews[i] << " error " << errors[i] << " rate " << rate << " lu " << lu);
    CHECK(rate > 0.8 * lu);
    CHECK(rate < 1.2 * lu);
  }
  CHECK(errors.back() < 1e-6);
}

TEST_CASE("preview window: a first iterate near the solution converges to it in fewer passes",
          "[preview]") {
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const BoundedSolution from_trim = invert_window(dynamics, 30.0, 2.0, 1e-3);
  // The window one interval before, at the same times: as near as a preview's windows are.
  const BoundedSolution before = invert_window(dynamics, 29.98, 2.0, 1e-3);
  int calls = 0;
  const FirstIterate shifted = [&](const InversionGrid& grid, std::span<double> theta,
                                   std::span<double> theta_dot) {
    ++calls;
    REQUIRE(theta.size() == grid.t.size());
    CHECK(theta[0] == dynamics.trim_theta());  // called on trim
    const BoundedPitchReference reference(before);
    for (std::size_t i = 0; i < grid.t.size(); ++i) {
      const PitchReferencePoint p = reference.at(grid.t[i]);
      theta[i] = p.theta;
      theta_dot[i] = p.theta_dot;
    }
  };
  const BoundedSolution warm = invert_window(dynamics, 30.0, 2.0, 1e-3, {}, shifted);
  CHECK(calls == 1);
  INFO("passes from trim " << from_trim.history.size() << ", from the window before "
                           << warm.history.size());
  CHECK(warm.history.size() < from_trim.history.size());
  REQUIRE(warm.grid.t == from_trim.grid.t);
  double largest = 0.0;
  for (std::size_t i = 0; i < warm.theta.size(); ++i)
    largest = std::max(largest, std::abs(warm.theta[i] - from_trim.theta[i]));
  // Both stop once a pass moves theta by less than the tolerance, 1e-10 rad.
  CHECK(largest < 1e-10);
}

TEST_CASE("preview window: theta'' on the nodes kept only, the same as on the whole window",
          "[preview]") {
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  // The preview's options: a residual needs theta'' at every node.
  const InversionOptions options{.compute_residual = false};
  // Kept parts ending inside a segment, and at the knot t = 0, where theta'' jumps.
  for (const auto& [start, until] : {std::pair{10.0, 10.05}, std::pair{-0.04, 0.0}}) {
    const BoundedSolution whole = invert_window(dynamics, start, 2.0, 1e-3, options);
    const BoundedSolution part = invert_window(dynamics, start, 2.0, 1e-3, options, {}, until);
    const std::size_t n = nodes_until(whole.grid.t, until);
    INFO("window from " << start << " s, kept to " << until << " s: " << n << " nodes");
    CHECK(whole.grid.t[n - 1] >= until);
    CHECK(whole.grid.t[n - 2] < until);
    CHECK(part.theta == whole.theta);
    REQUIRE(part.theta_ddot_left.size() == n);
    REQUIRE(part.theta_ddot_right.size() == n);
    CHECK(std::equal(part.theta_ddot_left.begin(), part.theta_ddot_left.end(),
                     whole.theta_ddot_left.begin()));
    CHECK(std::equal(part.theta_ddot_right.begin(), part.theta_ddot_right.end(),
                     whole.theta_ddot_right.begin()));
  }
  const BoundedSolution at_knot = invert_window(dynamics, -0.04, 2.0, 1e-3);
  const std::size_t knot = nodes_until(at_knot.grid.t, 0.0) - 1;
  CHECK(at_knot.grid.t[knot] == 0.0);
  CHECK(at_knot.theta_ddot_left[knot] != at_knot.theta_ddot_right[knot]);
}

TEST_CASE("preview window: on a slice of a grid shared by all windows, as on its own grid",
          "[preview]") {
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const std::vector<double> breaks = dynamics.breakpoints();
  SharedGridPoints shared(dynamics, make_inversion_grid(-3.0, 130.0, breaks, 0.01));
  const InversionOptions options{.compute_residual = false};
  // Windows inside the manoeuvre and with its start or its end inside them.
  for (const double start : {-1.0, 30.0, 118.5}) {
    InversionGrid own = make_inversion_grid(start, start + 2.0, breaks, 0.01);
    InversionGrid slice = own;
    const std::optional<std::size_t> offset = shared.match(slice);
    REQUIRE(offset);
    double moved = 0.0;  // the slice's nodes are the shared grid's, to rounding the window's
    for (std::size_t i = 0; i < own.t.size(); ++i) {
      CHECK(slice.t[i] == shared.grid().t[*offset + i]);
      moved = std::max(moved, std::abs(slice.t[i] - own.t[i]));
    }
    CHECK(moved < 1e-12);
    const BoundedSolution alone = picard_on_grid(dynamics, own, 1e-3, options);
    PicardWindow window;
    window.shared = &shared;
    window.offset = *offset;
    const BoundedSolution sliced = picard_on_grid(dynamics, slice, 1e-3, options, window);
    double largest = 0.0;
    for (std::size_t i = 0; i < alone.theta.size(); ++i)
      largest = std::max(largest, std::abs(sliced.theta[i] - alone.theta[i]));
    INFO("window from " << start << " s: nodes moved by " << moved << " s, theta by " << largest);
    CHECK(largest < 1e-13);
    // At the same nodes, F from the shared points is F from the window's own, bit for bit.
    BoundedSolution a = sliced, b = sliced;
    GridSecondDerivatives(dynamics, slice).fill(a);
    GridSecondDerivatives(shared, *offset, slice).fill(b);
    CHECK(a.theta_ddot_right == b.theta_ddot_right);
    CHECK(a.theta_ddot_left == b.theta_ddot_left);
  }
  // No slice: a start off the grid's nodes, or knots that are not the grid's.
  InversionGrid off_nodes = make_inversion_grid(30.005, 32.005, breaks, 0.01);
  CHECK_FALSE(shared.match(off_nodes));
  SharedGridPoints without_knots(dynamics, make_inversion_grid(-3.0, 130.0, {}, 0.01));
  InversionGrid with_knot = make_inversion_grid(-1.0, 1.0, breaks, 0.01);
  CHECK_FALSE(without_knots.match(with_knot));
}

TEST_CASE("preview reference: along the NOE each window takes about one Picard pass", "[preview]") {
  // Each window starts from the three before it, extrapolated: one pass then moves theta by
  // less than the tolerance wherever no breakpoint enters or leaves the window.
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const PreviewPitchReference reference(dynamics, {.preview_s = 2.0, .interval_s = 0.02});
  const double passes_per_window =
      static_cast<double>(reference.total_iterations()) / static_cast<double>(reference.windows());
  INFO(reference.windows() << " windows, " << reference.total_iterations() << " passes, at most "
                           << reference.max_iterations());
  CHECK(reference.windows() > 6000);
  CHECK(passes_per_window < 1.2);
  // The windows from trim alone take 4 to 6 passes each.
  const InversionOptions options = reference.options().inversion;
  CHECK(invert_window(dynamics, 30.0, 2.0, 0.0, options).history.size() >= 4);
}

TEST_CASE("preview reference: tends to the noncausal theta* as Tp grows, at the saddle's rate",
          "[preview]") {
  const LinearSaddle saddle = linear_saddle(bump);
  const BoundedPitchReference noncausal(invert_picard(saddle));
  const double lu = saddle.unstable_eigenvalue();
  // Each blend on its own: two windows up to Tp = 64 intervals, six from there.
  for (const auto& [previews, blend] :
       {std::pair{std::vector<double>{0.4, 0.8, 1.2}, PreviewBlend::two_windows},
        std::pair{std::vector<double>{1.5, 2.0, 2.5}, PreviewBlend::six_windows}}) {
    std::vector<double> worst;
    for (const double tp : previews) {
      const PreviewPitchReference preview(saddle, {.preview_s = tp, .interval_s = 0.02});
      CHECK(preview.blend() == blend);
      double e = 0.0;
      for (double t = -3.0; t < 9.0; t += 0.0137) {
        e = std::max(e, std::abs(preview.at(t).theta - noncausal.at(t).theta));
      }
      worst.push_back(e);
    }
    for (std::size_t i = 1; i < worst.size(); ++i) {
      const double ratio = worst[i - 1] / worst[i];
      const double expected = std::exp(lu * (previews[i] - previews[i - 1]));
      INFO("Tp " << previews[i] << " max error " << worst[i] << " ratio " << ratio);
      CHECK(ratio == Approx(expected).epsilon(0.05));
    }
  }
}

namespace {

// The largest |third derivative| of theta* of `r` over the bump, from third differences at a
// step of `h`.
double largest_third_derivative(const PitchReference& r, double h) {
  double largest = 0.0;
  for (double t = 0.1; t < 6.0; t += h) {
    const double d3 =
        r.at(t + 2.0 * h).theta - 3.0 * r.at(t + h).theta + 3.0 * r.at(t).theta - r.at(t - h).theta;
    largest = std::max(largest, std::abs(d3) / (h * h * h));
  }
  return largest;
}

}  // namespace

TEST_CASE("preview reference: the six-window blend follows the windows without a ripple",
          "[preview]") {
  // Windows that drift from one to the next: the two-window blend turns the drift into a ripple
  // of the interval's period, whose third derivative is many times the reference's own; the
  // six-window B-spline blend keeps that of the noncausal theta*.
  const LinearSaddle saddle = linear_saddle(bump);
  const BoundedPitchReference noncausal(invert_picard(saddle));
  const PreviewPitchReference two(saddle, {.preview_s = 1.0, .interval_s = 0.02});
  const PreviewPitchReference six(saddle, {.preview_s = 1.3, .interval_s = 0.02});
  REQUIRE(two.blend() == PreviewBlend::two_windows);
  REQUIRE(six.blend() == PreviewBlend::six_windows);
  const double h = 0.02 / 8.0;
  const double own = largest_third_derivative(noncausal, h);
  const double ripple_two = largest_third_derivative(two, h);
  const double ripple_six = largest_third_derivative(six, h);
  INFO("largest third derivative: noncausal " << own << ", two windows " << ripple_two
                                              << ", six windows " << ripple_six);
  CHECK(ripple_two > 10.0 * own);
  CHECK(ripple_six < 1.5 * own);
  // Both blends are a partition of unity: level flight long after the bump is trim.
  CHECK(six.at(40.0).theta == kTrim);
  CHECK(six.describe().at("blended_windows") == 6);
  CHECK(two.describe().at("blended_windows") == 2);
}

TEST_CASE("preview reference: theta*(t) depends on the command up to t + Tp only", "[preview]") {
  // Two forcings equal before 3 s: the references agree bit for bit while t + Tp < 3 s.
  const auto changed = [](double t) { return t < 3.0 ? bump(t) : 2.0 * bump(t) + 0.3; };
  const LinearSaddle a = linear_saddle(bump), b = linear_saddle(changed);
  const PreviewOptions options{.preview_s = 1.0, .interval_s = 0.05};
  const PreviewPitchReference ra(a, options), rb(b, options);
  double t = -1.5;
  for (; t + options.preview_s < 3.0; t += 0.0071) {
    REQUIRE(ra.at(t).theta == rb.at(t).theta);
    REQUIRE(ra.at(t).theta_dot == rb.at(t).theta_dot);
  }
  CHECK(ra.at(t + 0.1).theta != rb.at(t + 0.1).theta);
  // Trim before the command enters the window.
  CHECK(ra.at(-options.preview_s - 0.2).theta == kTrim);
  CHECK(ra.at(-options.preview_s - 0.2).theta_dot == 0.0);
}

TEST_CASE(
    "preview reference: a recompute interval or a window count out of range is refused by name",
    "[preview]") {
  // The path of the ParameterError, "accepted", or the kind of any other error.
  const auto refused = [](const SaddleDynamics& d, const PreviewOptions& o) -> std::string {
    try {
      const PreviewPitchReference r(d, o);
    } catch (const ParameterError& e) {
      return e.path();
    } catch (const std::exception& e) {
      return std::string("other error: ") + e.what();
    }
    return "accepted";
  };
  const LinearSaddle saddle = linear_saddle(bump);
  CHECK(refused(saddle, {.preview_s = 2.0, .interval_s = 1e-30}) == "recompute_interval_s");
  CHECK(refused(saddle, {.preview_s = 2.0, .interval_s = 1e-20}) == "recompute_interval_s");
  CHECK(refused(saddle, {.preview_s = 2.0, .interval_s = 1e-6}) == "recompute_interval_s");
  CHECK(refused(saddle, {.preview_s = 2.0, .interval_s = 9e-4}) == "recompute_interval_s");
  CHECK(refused(saddle, {.preview_s = 2.0, .interval_s = 1.5}) == "recompute_interval_s");
  CHECK(refused(saddle, {.preview_s = 1e-3, .interval_s = 5e-4}) == "preview_s");
  CHECK(refused(saddle, {.preview_s = 2e3, .interval_s = 0.02}) == "preview_s");
  // A manoeuvre of 1e12 s: more windows than the limit at every interval the range allows.
  const LinearSaddle long_saddle(kTrim, kA43, kA44, bump, {0.0, 1e12});
  CHECK(refused(long_saddle, {.preview_s = 2.0, .interval_s = 0.02}) == "recompute_interval_s");
  CHECK(refused(long_saddle, {.preview_s = 1e3, .interval_s = 500.0}) == "recompute_interval_s");
  try {
    const PreviewPitchReference r(saddle, {.preview_s = 2.0, .interval_s = 1e-30});
  } catch (const ParameterError& e) {
    CHECK(e.reason().find("from 0.001 s to half the preview (1 s)") != std::string::npos);
  }
  try {
    const PreviewPitchReference r(long_saddle, {.preview_s = 2.0, .interval_s = 0.02});
  } catch (const ParameterError& e) {
    CHECK(e.reason().find("at most 1000000 windows") != std::string::npos);
  }
  // The shortest interval and the shortest preview are computed: one window per interval.
  const PreviewPitchReference finest(saddle, {.preview_s = 2e-3, .interval_s = 1e-3});
  const double span = 2.0 * std::numbers::pi + choose_horizon(saddle, 1e-13).after_s + 2e-3;
  CHECK(std::abs(static_cast<double>(finest.windows()) - span / 1e-3) < 3.0);
}

TEST_CASE("preview controller: parameters refused with their JSON path", "[preview]") {
  const DesignContext context{.design_model = scale(dc8_default()), .command = paper_noe()};
  const auto refused = [&](const std::string& name, const json& given) {
    try {
      make_controller(name, context, given);
    } catch (const ParameterError& e) {
      return e.path();
    }
    return std::string("accepted");
  };
  const std::string preview = "feedforward_feedback_preview";
  CHECK(refused(preview, {{"preview_s", 0.0}}) == "parameters.preview_s");
  CHECK(refused(preview, {{"preview_s", -1.0}}) == "parameters.preview_s");
  CHECK(refused(preview, {{"preview_s", "long"}}) == "parameters.preview_s");
  CHECK(refused(preview, {{"preview_s", 1e4}}) == "parameters.preview_s");
  CHECK(refused(preview, {{"preview", 1.0}}) == "parameters.preview");
  CHECK(refused(preview, {{"recompute_interval_s", 0.0}}) == "parameters.recompute_interval_s");
  CHECK(refused(preview, {{"recompute_interval_s", 1e-30}}) == "parameters.recompute_interval_s");
  CHECK(refused(preview, {{"recompute_interval_s", 1e-20}}) == "parameters.recompute_interval_s");
  CHECK(refused(preview, {{"recompute_interval_s", 9e-4}}) == "parameters.recompute_interval_s");
  CHECK(refused(preview, {{"preview_s", 1e-3}}) == "parameters.preview_s");
  CHECK(refused(preview, {{"preview_s", 1.0}, {"recompute_interval_s", 0.6}}) ==
        "parameters.recompute_interval_s");
  CHECK(refused(preview, {{"blend", "three_windows"}}) == "parameters.blend");
  CHECK(refused(preview, {{"blend", 6}}) == "parameters.blend");
  // Six windows need a preview of six intervals: 0.1 s holds 5 of the default 0.02 s.
  CHECK(refused(preview, {{"preview_s", 0.1}, {"blend", "six_windows"}}) == "parameters.blend");
  CHECK(refused(preview, {{"preview_s", 0.12}, {"blend", "six_windows"}}) == "accepted");
  CHECK(refused(preview, {{"preview_s", 0.1}, {"blend", "two_windows"}}) == "accepted");
  CHECK(refused("feedforward_feedback", {{"inversion", "newton"}}) == "parameters.inversion");
  CHECK(refused("feedforward_feedback", {{"inversion", 1}}) == "parameters.inversion");
}

TEST_CASE("preview controller: designed by name, its reference the preview inversion",
          "[preview]") {
  const DesignContext context{.design_model = scale(dc8_default()), .command = paper_noe()};
  const auto c = make_controller("feedforward_feedback_preview", context, {{"preview_s", 1.0}});
  const auto& tracking = dynamic_cast<const TrackingController&>(*c);
  const auto& reference = dynamic_cast<const PreviewPitchReference&>(tracking.reference());
  CHECK(reference.options().preview_s == 1.0);
  CHECK(reference.options().interval_s == 0.02);          // the default
  CHECK(reference.blend() == PreviewBlend::two_windows);  // automatic: 1 s is 50 intervals
  const auto at_two_seconds = make_controller("feedforward_feedback_preview", context, {});
  const auto& six = dynamic_cast<const PreviewPitchReference&>(
      dynamic_cast<const TrackingController&>(*at_two_seconds).reference());
  CHECK(six.blend() == PreviewBlend::six_windows);  // 100 intervals
  CHECK(six.describe().at("blend") == "six_windows");
  CHECK(reference.first_window_s() <= -1.0);
  CHECK(c->name() == "feedforward_feedback_preview");
}

TEST_CASE("picard_then_collocation: collocation's bounded solution where Picard fails",
          "[preview][collocation]") {
  // The envelope's shortest cell where Picard runs out of iterations and collocation converges.
  const EnvelopeSettings envelope;
  const double height = envelope_height_m(envelope, 9), duration = envelope_duration_s(envelope, 0);
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = 130.0, .height_m = height, .duration_s = duration, .speed_before_mps = 130.0});
  const InternalDynamics dynamics(scale(dc8_default()), command, 130.0);
  CHECK_THROWS_AS(invert_picard(dynamics), InversionError);
  const BoundedSolution s = invert_bounded(dynamics, InversionMethod::picard_then_collocation);
  CHECK(s.method == "collocation");
  CHECK(s.history.back().residual_41 < 1e-4);
  double deviation = 0.0;
  for (const double theta : s.theta) deviation = std::max(deviation, std::abs(theta - kTrim));
  // A steep pitch-up (about 0.9 rad at its peak here), but bounded: inside the +-pi/2 where the
  // model holds, and trim at both ends of the horizon.
  CHECK(deviation < std::numbers::pi / 2.0);
  CHECK(deviation > 0.05);
  CHECK(std::abs(s.theta.front() - kTrim) < 1e-9);  // trim at both ends: bounded
  CHECK(std::abs(s.theta.back() - kTrim) < 1e-9);

  const DesignContext context{.design_model = scale(dc8_default()), .command = command};
  CHECK_THROWS_AS(make_controller("feedforward_feedback", context, json::object()), InversionError);
  CHECK_NOTHROW(
      make_controller("feedforward_feedback", context, {{"inversion", "picard_then_collocation"}}));
}

TEST_CASE("picard_then_collocation: Picard's solution, bit for bit, where Picard converges",
          "[preview][collocation]") {
  const InternalDynamics dynamics(scale(dc8_default()), paper_noe(), 130.0);
  const BoundedSolution picard = invert_picard(dynamics);
  const BoundedSolution both = invert_bounded(dynamics, InversionMethod::picard_then_collocation);
  CHECK(both.method == "picard");
  CHECK(both.theta == picard.theta);
  CHECK(both.theta_dot == picard.theta_dot);
  CHECK(inversion_method_from_string("collocation") == InversionMethod::collocation);
  CHECK_THROWS_AS(inversion_method_from_string("newton"), InputError);
}

TEST_CASE("preview controller: more windows than the limit is a parameter error", "[preview]") {
  // A 1e4 s manoeuvre at the shortest interval: about 1e7 windows.
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 1e4, .speed_before_mps = 130.0});
  const DesignContext context{.design_model = scale(dc8_default()), .command = command};
  try {
    make_controller("feedforward_feedback_preview", context, {{"recompute_interval_s", 1e-3}});
    FAIL("accepted");
  } catch (const ParameterError& e) {
    CHECK(e.path() == "parameters.recompute_interval_s");
    CHECK(e.reason().find("at most 1000000 windows") != std::string::npos);
  }
}
