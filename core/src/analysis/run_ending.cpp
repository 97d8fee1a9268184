#include "ctol/analysis/run_ending.hpp"

namespace ctol {

const char* to_string(RunEnding ending) {
  return enum_name(kRunEndingNames, ending);
}

RunEnding run_ending_from_string(std::string_view name) {
  return enum_from_name(kRunEndingNames, name, "run ending");
}

std::vector<RunEnding> all_run_endings() {
  return enum_values(kRunEndingNames);
}

bool is_failure_class(RunEnding ending) {
  return ending != RunEnding::within_limits && ending != RunEnding::beyond_limits;
}

RunEnding run_ending_of(SimulationFailure failure) {
  switch (failure) {
    case SimulationFailure::transform_infeasible:
      return RunEnding::transform_infeasible;
    case SimulationFailure::diverged:
    case SimulationFailure::integrator:
      break;
  }
  return RunEnding::diverged;
}

}  // namespace ctol
