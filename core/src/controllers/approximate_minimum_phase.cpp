// "approximate_minimum_phase" (refs 3, 5, 17): designed on the model with eps = 0, where the
// outputs have relative degree 4 and the system is exactly linearisable.
#include <cmath>

#include <nlohmann/json.hpp>

#include "ctol/control/approximate_minimum_phase.hpp"
#include "ctol/controllers/controller_registry.hpp"

namespace ctol {
namespace {

std::unique_ptr<Controller> make_approximate_minimum_phase(const DesignContext& c,
                                                           const nlohmann::json& p) {
  double thrust = 0.0;
  if (!p["initial_thrust"].is_null()) {
    thrust = p["initial_thrust"].get<double>();
  } else if (c.start_trim) {
    thrust = c.start_trim->controls.u_x;  // u_x at the flown aircraft's trim, u_x' = 0
  } else {
    thrust =
        level_trim_without_coupling(minimum_phase_approximation(c.design_model), c.airspeed_mps)
            .controls.u_x;
  }
  return std::make_unique<ApproximateMinimumPhaseController>(c.design_model, c.command,
                                                             p["lambda"].get<double>(), thrust);
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "approximate_minimum_phase",
               .summary = "designed with eps = 0 (refs 3, 5, 17): exact linearisation, error "
                          "poles (s + lambda)^4",
               .parameters = {{.name = "lambda",
                               .default_value = 2.0,
                               .description = "error poles (s + lambda)^4, 1/s",
                               .minimum = 0.0,
                               .maximum = 1e3,
                               .minimum_excluded = true},
                              {.name = "initial_thrust",
                               .description = "u_x = T/(m g) of its thrust state at the start; "
                                              "null: the flown aircraft's trim when the run "
                                              "starts in trim, else the eps = 0 model's level "
                                              "trim",
                               .minimum = 0.0,
                               .maximum = 10.0}},
               .make = make_approximate_minimum_phase,
               .rank = 20});

}  // namespace ctol
