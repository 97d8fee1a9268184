#include "ctol/sweep/run_class.hpp"

#include <vector>

namespace ctol {

const char* to_string(RunClass run_class) {
  return enum_name(kRunClassNames, run_class);
}

RunClass run_class_from_string(std::string_view name) {
  return enum_from_name(kRunClassNames, name, "run class");
}

std::vector<RunClass> all_run_classes() {
  return enum_values(kRunClassNames);
}

std::vector<RunClass> flown_run_classes() {
  std::vector<RunClass> classes = all_run_classes();
  std::erase(classes, RunClass::no_trim);
  return classes;
}

RunClass run_class_of(SimulationFailure failure) {
  return static_cast<RunClass>(run_ending_of(failure));
}

}  // namespace ctol
