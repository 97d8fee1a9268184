// Turbulence Monte Carlo: the paper's NOE flown through Dryden turbulence (turbulence.hpp) at
// low altitude, light, moderate and severe, by every method of the comparison and the integral
// controller, each designed on the aircraft's own (exact) model; the controllers measure the
// inertial state, the gusts act on the air-relative velocity of the aircraft.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/model/turbulence.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct TurbulenceSettings {
  std::vector<TurbulenceIntensity> intensities = {
      TurbulenceIntensity::light, TurbulenceIntensity::moderate, TurbulenceIntensity::severe};
  std::size_t seeds = 200;       // per intensity
  std::uint64_t first_seed = 1;  // realisation k of every intensity has seed first_seed + k
  double height_above_ground_m = 30.0;
  // The paper's manoeuvre at constant speed (no speed step), simulated for its duration.
  NoeParameters noe{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = 130.0};
  std::vector<std::string> methods = {"naive_inversion", "approximate_minimum_phase",
                                      "feedback_only", "feedforward_feedback",
                                      "feedforward_feedback_integral"};
  AircraftData aircraft = dc8_default();          // the design model and the flown aircraft
  ActuatorLimits limits = dc8_actuator_limits();  // reported against (the actuators are ideal)
  std::string integrator = "cvode_adams";
  double relative_tolerance = 1e-6;  // of the integrator (its other settings its defaults)
};

TurbulenceSettings turbulence_smoke_settings();  // 2 seeds per intensity
// 1 (still air) + intensities x seeds; InputError beyond kMaxStudyCases.
std::uint64_t turbulence_case_count(const TurbulenceSettings& settings);
nlohmann::json to_json(const TurbulenceSettings& settings);
TurbulenceSettings turbulence_settings_from_json(const nlohmann::json& document);

// Case 0 flies in still air; case 1 + i * seeds + k flies intensity i with seed first_seed + k
// (the same seeds for every intensity: a realisation differs between them only in its scale).
// Every run starts at the aircraft's level trim at the speed, with ideal actuators (their limits
// reported). A row: {"index", "intensity", "seed", "runs": {method: to_json(CaseOutcome)}}.
class TurbulenceStudy final : public SweepStudy {
 public:
  explicit TurbulenceStudy(TurbulenceSettings settings);
  std::string name() const override { return "turbulence"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override;
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "samples.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // Per method and intensity: runs, classes, fraction diverged, fraction whose commanded
  // controls left the actuator limits, percentiles 50/90/99 of the max total error (failures as
  // an infinite error); still air apart.
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  // gusts_<intensity>_seed<k>.csv of the first seed of each intensity, over the run's grid.
  std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& rows) const override;

  // The disturbance of a case (intensity none for case 0).
  Disturbance disturbance_of(std::size_t index) const;
  const TurbulenceSettings& turbulence_settings() const { return settings_; }

 private:
  GustFieldOptions gust_options() const;

  TurbulenceSettings settings_;
  std::shared_ptr<const Command> command_;
  TrimPoint trim_;
  std::vector<std::shared_ptr<const Controller>> controllers_;  // in the order of methods
};

}  // namespace ctol
