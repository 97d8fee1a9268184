// The tracking envelope: where the paper's methods stop working over a grid of NOE heights and
// durations, with ideal and limited actuators, next to where the stable inversion stops
// converging (Picard) and whether Newton collocation still converges there.
#pragma once

#include <cstddef>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/model/actuators.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/reference/manoeuvre_limits.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct EnvelopeSettings {
  // Both axes log-spaced, ends included: H_i = H_min (H_max/H_min)^(i/(n-1)), likewise T.
  std::size_t heights = 24;
  std::size_t durations = 24;
  double height_min_m = 50.0;
  double height_max_m = 4000.0;
  double duration_min_s = 8.0;
  double duration_max_s = 240.0;
  double speed_mps = 130.0;  // constant: no speed step, the start is the level trim there
  // Simulated after the manoeuvre ends, so that the return to level flight counts.
  double tail_s = 20.0;
  AircraftData aircraft = dc8_default();  // the true plant and the design model alike
  ActuatorLimits limits = dc8_actuator_limits();
  // A registered integrator (integrator_registry.hpp) with its default tolerances, or
  // fastest_equal_accuracy (sweep.hpp). Not that by default: near the envelope's edge its
  // feedback-only runs are less accurate than CVODE's (docs/performance.md, Sweeps).
  std::string integrator = "cvode_adams";
  // What supplies the feedforward runs' theta*: "picard" (the paper's method: a cell where it
  // fails is inversion_failed), "collocation", or "picard_then_collocation" (collocation's
  // solution where Picard fails). The settings name it only when it is not picard.
  std::string inversion = "picard";
};

// The ranges the study accepts are those of every manoeuvre (reference/manoeuvre_limits.hpp):
// heights in (0, kMaxHeightM] m, durations in (0, kMaxDurationS] s and a tail in
// [0, kMaxDurationS] s. InputError beyond them.

// The tiny grid of the smoke test: 2 x 2, H 50-100 m, T 20-30 s.
EnvelopeSettings envelope_smoke_settings();
// "HxT", e.g. "24x24": InputError (one line) unless both are counts (parse_count) >= 1 and
// their product is at most kMaxStudyCases.
std::pair<std::size_t, std::size_t> parse_grid(std::string_view text);
double envelope_height_m(const EnvelopeSettings& settings, std::size_t i);
double envelope_duration_s(const EnvelopeSettings& settings, std::size_t j);
nlohmann::json to_json(const EnvelopeSettings& settings);
EnvelopeSettings envelope_settings_from_json(const nlohmann::json& document);

// The runs of every cell, in this order: feedback_only and feedforward_feedback, each on the
// ideal and on the limited plant ("feedback_only_ideal", ...).
const std::vector<std::string>& envelope_runs();

// Case index = j * heights + i for height i and duration j. A cell's row:
//   {"index", "height_m", "duration_s",
//    "picard": {"class" (ok | inversion_failed), "failure" (none | max_iterations | growing |
//               transform: an iterate where (13)-(14) has no solution | not_finite | other),
//               "iterations", "final_update_rad",
//               "contraction_max", "contraction_last", "message"},
//    "collocation": {"class" (not_run where Picard converged | ok | inversion_failed),
//                    "iterations", "message"},
//    "runs": {name: to_json(CaseOutcome)}}
// The contraction ratios are update_k / update_(k-1) over k >= 2 (the largest and the last):
// below 1 Picard contracts. The feedforward is designed once per cell on the nominal model and
// serves the ideal and the limited run; feedback_only runs from the plant's trim at the speed.
class EnvelopeStudy final : public SweepStudy {
 public:
  explicit EnvelopeStudy(EnvelopeSettings settings);
  std::string name() const override { return "envelope"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override;
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "cells.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // Cells per class for every run; per duration, the largest height below which every cell is
  // ok (for each run, for Picard, and for an inversion by either method), and per height the
  // shortest such duration; the error range of the ok cells.
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  const EnvelopeSettings& envelope_settings() const { return settings_; }

 private:
  EnvelopeSettings settings_;
  ScaledModel design_;
  std::shared_ptr<const Plant> ideal_, limited_;
  TrimPoint trim_;
};

}  // namespace ctol
