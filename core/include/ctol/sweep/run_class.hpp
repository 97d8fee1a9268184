// The class of a run of a study: how it ended (RunEnding), judged against the limits of the
// actuators: ok within them (or on a plant without limits), actuator_limits_exceeded when a
// limited plant's controller asked for more. A method breaking down is a result of a study, not
// an error. A study builds its controllers in code, so controller_error is no run class.
#pragma once

#include <string_view>
#include <vector>

#include "ctol/analysis/run_ending.hpp"
#include "ctol/foundation/enum_names.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

enum class RunClass {
  ok = ending_value(RunEnding::within_limits),
  diverged = ending_value(RunEnding::diverged),
  inversion_failed = ending_value(RunEnding::inversion_failed),
  transform_infeasible = ending_value(RunEnding::transform_infeasible),
  actuator_limits_exceeded = ending_value(RunEnding::beyond_limits),
  no_trim = ending_value(RunEnding::no_trim),
};
// In the order of the studies' class counts.
inline constexpr EnumNames<RunClass, 6> kRunClassNames = {{
    {RunClass::ok, "ok"},
    {RunClass::diverged, "diverged"},
    {RunClass::inversion_failed, "inversion_failed"},
    {RunClass::transform_infeasible, "transform_infeasible"},
    {RunClass::actuator_limits_exceeded, "actuator_limits_exceeded"},
    {RunClass::no_trim, "no_trim"},
}};
const char* to_string(RunClass run_class);
RunClass run_class_from_string(std::string_view name);  // UnknownNameError naming the known ones
std::vector<RunClass> all_run_classes();
// The classes a run can end in once it has a level trim to start from (all but no_trim).
std::vector<RunClass> flown_run_classes();
constexpr RunEnding ending_of(RunClass run_class) {
  return static_cast<RunEnding>(run_class);
}
// The class of a run that ended in `failure` (run_ending_of).
RunClass run_class_of(SimulationFailure failure);

}  // namespace ctol
