// "feedforward_feedback_preview": the paper's Fig 6 controller, eq (44), with a feedforward theta*
// that at time t knows the command only over [t, t + Tp]: the preview-limited stable inversion
// of the internal dynamics (41)-(42) on a receding window (preview_inversion.hpp).
#include <algorithm>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/inversion/preview_inversion.hpp"

namespace ctol {
namespace {

constexpr double kDefaultIntervalS = 0.02;

std::unique_ptr<Controller> make_feedforward_feedback_preview(const DesignContext& c,
                                                              const nlohmann::json& p) {
  PreviewOptions options;
  options.preview_s = p["preview_s"].get<double>();
  options.interval_s = p["recompute_interval_s"].is_null()
                           ? std::min(kDefaultIntervalS, 0.5 * options.preview_s)
                           : p["recompute_interval_s"].get<double>();
  if (options.interval_s > 0.5 * options.preview_s) {
    throw ParameterError(json_path("parameters", "recompute_interval_s"),
                         fmt::format("{} s is more than half the preview ({} s): the blend of two "
                                     "windows needs each to reach 2 intervals ahead",
                                     options.interval_s, options.preview_s));
  }
  options.inversion = c.inversion;
  options.inversion.compute_residual = false;  // a diagnostic, per window: not needed here
  const InternalDynamics dynamics(c.design_model, c.command, c.airspeed_mps);
  return std::make_unique<TrackingController>(
      c.design_model, c.command, feedback_gains_from(p),
      std::make_shared<const PreviewPitchReference>(dynamics, options),
      "feedforward_feedback_preview");
}

ParameterList preview_parameters() {
  ParameterList list = feedback_gain_parameters(printed_gains_with_feedforward());
  list.push_back({.name = "preview_s",
                  .default_value = 2.0,
                  .description = "preview time Tp, s: theta*(t) uses the command over [t, t + Tp]",
                  .minimum = 0.0,
                  .maximum = 1e3,
                  .minimum_excluded = true});
  list.push_back({.name = "recompute_interval_s",
                  .description = "a window is computed every this many seconds, at most half "
                                 "the preview; null: the smaller of 0.02 s and half the preview",
                  .minimum = 0.0,
                  .maximum = 500.0,
                  .minimum_excluded = true});
  return list;
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "feedforward_feedback_preview",
               .summary = "Fig 6's controller with a preview-limited feedforward: theta* from "
                          "receding windows [t, t + Tp] of the command; default the printed gains",
               .parameters = preview_parameters(),
               .make = make_feedforward_feedback_preview,
               .rank = 45});

}  // namespace ctol
