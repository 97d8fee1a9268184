#include "ctol/sweep/study_integrator.hpp"

#include <nlohmann/json.hpp>

#include "ctol/simulation/integrator_registry.hpp"

namespace ctol {

using nlohmann::json;

OdeOptions study_integrator(const std::string& setting, bool with_feedforward) {
  if (setting != fastest_equal_accuracy) return integrator_options(setting, json::object());
  if (with_feedforward) return integrator_options("cvode_adams", json::object());
  return integrator_options("verner7", {{"relative_tolerance", verner7_equal_accuracy_rtol}});
}

}  // namespace ctol
