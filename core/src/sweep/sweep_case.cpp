#include "ctol/sweep/sweep_case.hpp"

#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"

namespace ctol {

using nlohmann::json;

namespace {

// The class of a flown run on `plant` from its summary.
void classify(CaseOutcome& outcome, const Plant& plant) {
  outcome.run_class = RunClass::ok;
  outcome.message.clear();
  if (outcome.summary->failure) {
    outcome.run_class = run_class_of(outcome.summary->failure->kind);
    outcome.message = outcome.summary->failure->message;
  } else if (plant.actuators().mode == ActuatorMode::limited && outcome.summary->actuators &&
             !outcome.summary->actuators->feasible) {
    const ActuatorReport& a = *outcome.summary->actuators;
    outcome.run_class = RunClass::actuator_limits_exceeded;
    outcome.message = fmt::format(
        "commanded beyond the limits for {:.3g} s (thrust above max), {:.3g} s (thrust below "
        "idle), {:.3g} s (elevator travel)",
        a.seconds_thrust_above_max, a.seconds_thrust_below_min, a.seconds_elevator_beyond_max);
  }
}

// The controller of a case, or the outcome inversion_failed when its design fails.
std::shared_ptr<const Controller> controller_of(const SweepCase& c, CaseOutcome& outcome) {
  if (!c.plant || !c.controller) throw InputError("sweep case: no plant or no controller");
  try {
    return c.controller();
  } catch (const InversionError& e) {
    outcome.run_class = RunClass::inversion_failed;
    outcome.message = e.what();
    return nullptr;
  }
}

CaseOutcome fly(const SweepCase& c, const Controller& controller, bool watch_limits) {
  SimulationOptions options = c.options;
  options.stop_at_failure = true;
  options.watch_limits = watch_limits;
  CaseOutcome outcome;
  outcome.summary =
      simulate_summary(*c.plant, controller, c.initial_state, options, c.fallback_pitch_rad);
  classify(outcome, *c.plant);
  return outcome;
}

}  // namespace

CaseOutcome run_and_classify(const SweepCase& c) {
  CaseOutcome outcome;
  const std::shared_ptr<const Controller> controller = controller_of(c, outcome);
  if (!controller) return outcome;
  return fly(c, *controller, false);
}

std::pair<CaseOutcome, CaseOutcome> run_ideal_and_limited(
    const SweepCase& ideal, const std::shared_ptr<const Plant>& limited) {
  if (!ideal.plant || ideal.plant->actuators().mode != ActuatorMode::ideal || !limited ||
      limited->actuators().mode != ActuatorMode::limited || limited->actuator_state_size() != 0) {
    throw InputError(
        "run_ideal_and_limited: needs an ideal plant and a limited one without actuator dynamics");
  }
  // The ideal run watches the limits the limited plant would clamp at: they must be the same.
  const std::optional<ActuatorLimits>& watched = ideal.plant->actuators().limits;
  if (watched && watched != limited->actuators().limits) {
    throw InputError("run_ideal_and_limited: the two plants have different actuator limits");
  }
  CaseOutcome failed;
  const std::shared_ptr<const Controller> controller = controller_of(ideal, failed);
  if (!controller) return {failed, failed};
  CaseOutcome first = fly(ideal, *controller, true);
  if (first.summary->within_limits.value_or(false)) {
    CaseOutcome same = first;  // the limited plant would have let every control act unchanged
    classify(same, *limited);
    return {first, same};
  }
  SweepCase on_limited = ideal;
  on_limited.plant = limited;
  return {first, fly(on_limited, *controller, false)};
}

json to_json(const CaseOutcome& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  json j = {{"class", to_string(o.run_class)}, {"message", o.message}};
  const RunSummary* s = o.summary ? &*o.summary : nullptr;
  j["max_total_error_m"] = number_or_null(s ? s->tracking.max_total_error_m : nan);
  j["rms_total_error_m"] = number_or_null(s ? s->tracking.rms_total_error_m : nan);
  j["failed_at_s"] = number_or_null(s && s->failure ? s->failure->time_s : nan);
  j["simulated_s"] = number_or_null(s ? s->simulated_s : nan);
  j["feasible"] = s && s->actuators ? json(s->actuators->feasible) : json(nullptr);
  return j;
}

double number_at(const json& row, const char* key) {
  const auto it = row.find(key);
  if (it == row.end() || !it->is_number()) return std::numeric_limits<double>::quiet_NaN();
  return it->get<double>();
}

}  // namespace ctol
