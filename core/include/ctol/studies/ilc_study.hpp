// Iterative learning control against the trial number (docs/iterative-learning.md): the paper's
// NOE flown again and again by iterative_learning on the nominal aircraft and on perturbed
// aircraft drawn as the robustness study draws them, with ideal and with limited actuators, from
// the stable inversion's theta* and from the trim; the max total error of every trial beside the
// stable inversion's (feedforward_feedback's) on the same aircraft and actuators.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/controllers/iterative_learning.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct IlcStudySettings {
  // The perturbed aircraft: samples 0..samples-1 of each sigma of the robustness study's default
  // draw (seed 1, 500 samples per sigma of 5, 10 and 20 %): its cases 1 + s * 500 + k.
  std::vector<double> sigmas = {0.05, 0.10, 0.20};
  std::size_t samples = 50;  // per sigma, at most the robustness study's 500
  std::size_t trials = 10;   // trials 0..N flown per case
  // The learning's other settings: the registered controller's defaults.
  double q_cutoff_hz = LearningSettings{}.q_cutoff_hz;
  double input_weight = LearningSettings{}.input_weight;
  double input_norm_weight = LearningSettings{}.input_norm_weight;
  // The robustness study's manoeuvre: the paper's NOE at 130 m/s, no speed step, 120 s.
  NoeParameters noe{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = 130.0};
  AircraftData aircraft = dc8_default();  // the nominal aircraft, the design model
  ActuatorLimits limits = dc8_actuator_limits();
};

IlcStudySettings ilc_smoke_settings();  // 1 sample of 10 %, 2 trials, a 50 m, 20 s NOE
nlohmann::json to_json(const IlcStudySettings& settings);
IlcStudySettings ilc_settings_from_json(const nlohmann::json& document);

// "ideal", "limited"; "stable_inversion", "trim".
const std::vector<std::string>& ilc_actuators();
const std::vector<std::string>& ilc_starts();

// Case index = (a * 2 + m) * 2 + s: aircraft a (0 the nominal, 1 + i * samples + k sample k of
// sigma i), actuators m (ideal, limited), start s (stable_inversion, trim). Every run starts at
// the flown aircraft's own level trim, as in the robustness study. A row:
//   {"index", "aircraft", "robustness_case", "sigma", "sample", "actuators", "start",
//    "trim_theta_rad", "class" (ok, no_trim, inversion_failed, stopped), "message",
//    "trials": [to_json(LearningTrial) for trials 0..N]}
// Trial 0 from the stable inversion is feedforward_feedback's run, bit for bit: the study's
// reference error for that aircraft and actuators.
class IlcStudy final : public SweepStudy {
 public:
  explicit IlcStudy(IlcStudySettings settings);
  std::string name() const override { return "ilc"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override;
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "ilc.csv"; }
  // One line per case and trial.
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // The nominal aircraft per actuators and start: the error per trial, the stable inversion's,
  // the first trial within 1.1x and the first below it. Per sigma, actuators and start: the
  // median, p90 and max over the samples of the error and of its ratio to the stable
  // inversion's per trial, and the trials each sample takes to go below it.
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  // curves.csv (the figure's data: per group, actuators, start and trial) and table.md.
  std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& rows) const override;
  std::string markdown(const nlohmann::json& summary) const;

  // The flown aircraft of aircraft index a.
  AircraftData aircraft_of(std::size_t a) const;
  std::size_t aircraft_count() const;

 private:
  IlcStudySettings settings_;
  std::shared_ptr<const Command> command_;
  std::shared_ptr<const BoundedPitchReference> feedforward_;  // on the nominal design model
  std::vector<AircraftData> aircraft_;                        // index a
  std::vector<std::uint64_t> robustness_cases_;               // index a (0: nominal)
};

}  // namespace ctol
