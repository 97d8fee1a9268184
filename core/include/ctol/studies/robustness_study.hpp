// Model mismatch Monte Carlo: the paper's NOE flown by a true aircraft whose aerodynamic
// coefficients are off by lognormal factors, with the controllers (and the feedforward) still
// designed on the nominal model.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/aircraft.hpp"
#include "ctol/model/perturbation.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct RobustnessSettings {
  std::vector<double> sigmas = {0.05, 0.10, 0.20};  // of the lognormal factors exp(sigma z)
  std::size_t samples = 500;                        // per sigma
  std::uint64_t seed = 1;
  // The paper's manoeuvre at constant speed (no speed step), simulated for its duration.
  NoeParameters noe{
      .speed_mps = 130.0, .height_m = 250.0, .duration_s = 120.0, .speed_before_mps = 130.0};
  bool limited = true;                    // also run every sample with limited actuators
  AircraftData aircraft = dc8_default();  // the nominal aircraft: the design model
  ActuatorLimits limits = dc8_actuator_limits();
  // A registered integrator (integrator_registry.hpp) with its default tolerances, or
  // fastest_equal_accuracy (sweep.hpp), which gives every run the class and, where it is ok,
  // the error of cvode_adams to 3e-9 m (docs/performance.md).
  std::string integrator{fastest_equal_accuracy};
};

RobustnessSettings robustness_smoke_settings();  // 2 samples per sigma
// The cases of a study of these settings, 1 + sigmas x samples, without building it:
// InputError when there are more than kMaxStudyCases.
std::uint64_t robustness_case_count(const RobustnessSettings& settings);
nlohmann::json to_json(const RobustnessSettings& settings);
RobustnessSettings robustness_settings_from_json(const nlohmann::json& document);

// feedback_only_ideal, feedforward_feedback_ideal, then (when limited) the same _limited, then
// feedforward_feedback_integral_ideal (and _limited).
std::vector<std::string> robustness_runs(const RobustnessSettings& settings);

// Case 0 is the nominal aircraft (sigma 0, every factor 1); case 1 + s * samples + k is sample k
// of sigma s, whose standard normals come from CaseRandom(seed, case index). A row:
//   {"index", "sigma", "sample", "factors": {coefficient: factor}, "trim_theta_rad",
//    "runs": {name: to_json(CaseOutcome)}}
// Every run starts at the true (perturbed) aircraft's own level trim at the speed: the
// aircraft was flying level before the manoeuvre, which it can only do at its own trim. A true
// aircraft with no level trim (or data the model cannot use) is a result of its case: every run
// is class no_trim, "trim_theta_rad" null, its message saying why; it counts as a failed run
// (an infinite error) in the percentiles.
class RobustnessStudy final : public SweepStudy {
 public:
  explicit RobustnessStudy(RobustnessSettings settings);
  std::string name() const override { return "robustness"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override;
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "samples.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  // Per run and sigma: samples, cells per class, fraction diverged, and the 50/90/99 %
  // percentiles of the max total error (linear between order statistics) with every failed run
  // counted as an infinite error (null when a percentile falls on one); the nominal case apart.
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;

  // The true aircraft of a case (the nominal one for case 0).
  AircraftData aircraft_of(std::size_t index) const;
  const RobustnessSettings& robustness_settings() const { return settings_; }

 private:
  double sigma_of(std::size_t index) const;
  AerodynamicFactors factors_of(std::size_t index) const;

  RobustnessSettings settings_;
  std::shared_ptr<const Command> command_;
  std::shared_ptr<const Controller> controller_of(const std::string& run) const;

  std::shared_ptr<const Controller> feedback_only_, feedforward_;
  std::shared_ptr<const Controller> integral_ideal_, integral_limited_;
};

// The p-quantile (0 <= p <= 1) of `values` (+inf allowed) by linear interpolation between order
// statistics, as numpy's default; +inf when it reaches an infinite one, NaN when empty.
double percentile(std::vector<double> values, double p);

}  // namespace ctol
