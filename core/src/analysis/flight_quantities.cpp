#include "ctol/analysis/flight_quantities.hpp"

#include <cmath>

namespace ctol {

FlightQuantities flight_quantities(const Plant& plant, const TrajectorySample& sample) {
  const ScaledModel& model = plant.model();
  const Measurement m = measure(sample.state);
  const Controls& u = sample.controls;
  const double theta_dot = sample.state[state_index::theta_dot];
  FlightQuantities q;
  q.t_s = sample.t;
  q.airspeed_mps = m.path.v * model.g;
  q.flight_path_angle_rad = m.path.gamma;
  q.angle_of_attack_rad = m.path.alpha;
  q.pitch_rad = sample.state[state_index::theta];
  q.pitch_rate_radps = theta_dot;
  q.lift_over_weight = lift(model, m.path, theta_dot, u);
  q.drag_over_weight = drag(model, m.path.v, q.lift_over_weight);
  q.thrust_to_weight = u.u_x;
  q.load_factor_g = q.lift_over_weight * m.path.cos_alpha + q.drag_over_weight * m.path.sin_alpha;
  q.path_load_factor_g = q.lift_over_weight + u.u_x * m.path.sin_alpha;
  q.elevator_rad = plant.elevator_deflection(m, u);
  return q;
}

}  // namespace ctol
