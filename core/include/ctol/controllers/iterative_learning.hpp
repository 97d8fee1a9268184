// "iterative_learning": iterative learning control (ILC) of the scenario's manoeuvre, flown
// again and again on the scenario's plant (DesignContext::fly_trial). Trial 0 is the paper's
// controller (with the stable inversion's theta*, or the trim); between trials the corrections
// of its desired accelerations are updated from the last trial's errors,
//   u_{j+1} = Q (u_j + L e_j),
// L the norm-optimal update on the design model's linearisation (learning_update.hpp), Q a
// zero-phase low-pass. The controller a design returns carries the corrections learned from
// trials 0..N-1, so the run flown with it is trial N (docs/iterative-learning.md).
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/learning_update.hpp"
#include "ctol/controllers/controller_registry.hpp"

namespace ctol {

// What the learning starts from, the pitch reference of its controller: the stable inversion's
// theta* (the paper's feedforward + feedback; ILC learns what the model cannot see), or the
// design's level trim (no model-based feedforward: ILC learns all of it).
enum class LearningStart { stable_inversion, trim };
const char* to_string(LearningStart start);

struct LearningSettings {
  std::size_t trials = 10;  // N: trials 0..N-1 are flown in the design, the run is trial N
  LearningStart start = LearningStart::stable_inversion;
  double q_cutoff_hz = 5.0;         // the Q filter's cutoff
  double input_weight = 1e-4;       // R = r I (scaled units: s^4 per g^2 of correction, per sample)
  double input_norm_weight = 1e-5;  // S = s I on the correction itself (same units)
  double x_error_weight = 1.0;      // W = diag(w_x, w_z), per sample
  double z_error_weight = 1.0;
  FeedbackGains gains = printed_gains_with_feedforward();
};

// The settings of the registered controller's checked parameters.
LearningSettings learning_settings_from(const nlohmann::json& parameters);

// One trial: its errors and the corrections it flew.
struct LearningTrial {
  std::size_t trial = 0;
  double max_total_error_m = 0.0;  // max over the samples flown of sqrt(e_X^2 + e_Z^2)
  double rms_total_error_m = 0.0;
  double max_abs_ex_m = 0.0;
  double max_abs_ez_m = 0.0;
  double max_abs_correction_x_g = 0.0;  // of the corrections this trial flew
  double max_abs_correction_z_g = 0.0;
  std::optional<std::string> failure;  // a trial that stopped early: why, and when
  double failed_at_s = 0.0;
  std::optional<bool> within_limits;  // TrialFlight::within_limits (limited actuators only)
};
nlohmann::json to_json(const LearningTrial& trial);
// The record of trial `index`: what `flight` measured, flown by `controller`.
LearningTrial learning_trial(std::size_t index, const TrialFlight& flight,
                             const LearningTrackingController& controller);

struct LearningOutcome {
  // Carries the corrections learned from `trials` (those of the last trial that flew to the end,
  // when one did not).
  std::unique_ptr<LearningTrackingController> controller;
  std::vector<LearningTrial> trials;   // the trials flown in the design, 0..N-1 (fewer if stopped)
  std::size_t next_trial = 0;          // the trial the controller flies
  std::optional<std::string> stopped;  // why learning stopped before N trials
};

// Learns over settings.trials trials flown with context.fly_trial. Throws DesignError when the
// context has no trial runner (no plant known), InversionError when the start needs the stable
// inversion and it fails, and what the trial runner throws. A trial that stops early ends the
// learning: the controller keeps the corrections that last flew to the end.
LearningOutcome learn_feedforward(const DesignContext& context, const LearningSettings& settings);

// The controller of `settings` without corrections: trial 0.
std::unique_ptr<LearningTrackingController> unlearned_controller(const DesignContext& context,
                                                                 const LearningSettings& settings);

}  // namespace ctol
