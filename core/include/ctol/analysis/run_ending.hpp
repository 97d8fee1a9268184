// How a run ended: the one set of outcome classes behind a specification's verdict (Verdict,
// analysis/specification.hpp) and a study's run class (RunClass, sweep/run_class.hpp). A run that
// flew to its end is judged against limits, a specification's or a limited plant's actuators';
// a run that did not ends in a failure class, which both name alike. Each of Verdict and RunClass
// takes its values from here, so a verdict and a run class convert to a RunEnding exactly.
#pragma once

#include <string_view>
#include <vector>

#include "ctol/foundation/enum_names.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

enum class RunEnding {
  within_limits,         // ran to its end within every limit judged
  beyond_limits,         // ran to its end, and some limit judged was exceeded
  diverged,              // pitch or error past the run's limits, or the integrator gave up
  inversion_failed,      // the stable inversion behind the feedforward found no bounded solution
  transform_infeasible,  // the control transform (13)-(14) had no physical solution mid-run
  controller_error,      // the controller could not be built or threw an error of its own
  no_trim,  // the true (perturbed) aircraft has no level trim to start from, or its data leave
            // the model: nothing was flown
};

inline constexpr EnumNames<RunEnding, 7> kRunEndingNames = {{
    {RunEnding::within_limits, "within_limits"},
    {RunEnding::beyond_limits, "beyond_limits"},
    {RunEnding::diverged, "diverged"},
    {RunEnding::inversion_failed, "inversion_failed"},
    {RunEnding::transform_infeasible, "transform_infeasible"},
    {RunEnding::controller_error, "controller_error"},
    {RunEnding::no_trim, "no_trim"},
}};

const char* to_string(RunEnding ending);
RunEnding run_ending_from_string(std::string_view name);  // UnknownNameError otherwise
std::vector<RunEnding> all_run_endings();
// Neither within nor beyond the limits: the run did not fly to its end.
bool is_failure_class(RunEnding ending);
// integrator -> diverged (CVODE gives up when the state runs away), the others by name.
RunEnding run_ending_of(SimulationFailure failure);

// The value an enumerator of Verdict or RunClass takes from `ending`.
constexpr int ending_value(RunEnding ending) {
  return static_cast<int>(ending);
}

}  // namespace ctol
