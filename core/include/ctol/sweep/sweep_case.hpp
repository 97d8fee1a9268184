// One closed-loop case of a study, run and classified: its outcome is data (a RunClass and the
// run's summary), since a method breaking down is a result of a study, not an error.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/simulation/simulation.hpp"
#include "ctol/sweep/run_class.hpp"

namespace ctol {

struct SweepCase {
  std::shared_ptr<const Plant> plant;
  // Builds (or hands out a shared) controller; an InversionError it throws is the case's result
  // (inversion_failed). Controllers are used read-only, so one may serve many threads.
  std::function<std::shared_ptr<const Controller>()> controller;
  State initial_state;
  SimulationOptions options;        // stop_at_failure is forced on: a failure is a result
  double fallback_pitch_rad = 0.0;  // summarize(): pitch deviation without a theta*
};

struct CaseOutcome {
  RunClass run_class = RunClass::ok;
  std::string message;                // why it failed; empty when ok
  std::optional<RunSummary> summary;  // absent when no controller could be built
};

// Runs one case and classifies it: a failure of the simulation by its kind, an InversionError
// of the controller's design as inversion_failed, a limited plant whose controller asked for
// more than its limits (ActuatorReport::feasible false) as actuator_limits_exceeded. Other
// errors (bad input, a bug) propagate.
CaseOutcome run_and_classify(const SweepCase& sweep_case);

// A case on an ideal plant, and the same case on `limited`: the same aircraft and limits,
// limited actuators without dynamics. When no evaluation of the ideal run (right-hand side or
// output) asked for controls beyond the limits (Plant::within_limits), the limited plant lets
// every control act unchanged, so its run would evaluate the same right-hand side at the same
// points and give the same numbers bit for bit: its outcome is the ideal run's, classified for
// the limited plant, and it is not flown. Otherwise both are flown. InputError for other plants.
std::pair<CaseOutcome, CaseOutcome> run_ideal_and_limited(
    const SweepCase& ideal, const std::shared_ptr<const Plant>& limited);

// {"class", "message", "max_total_error_m", "rms_total_error_m", "failed_at_s", "simulated_s",
// "feasible"}; unknown numbers are null (read back as NaN by number_at).
nlohmann::json to_json(const CaseOutcome& outcome);
// A number of a row: null (JSON's NaN) and a missing key give NaN.
double number_at(const nlohmann::json& row, const char* key);

}  // namespace ctol
