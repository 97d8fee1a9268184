#include "ctol/model/plant.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

void check_actuators(const Actuators& actuators) {
  if (actuators.limits) validate(*actuators.limits);
  if (actuators.mode == ActuatorMode::limited && !actuators.limits) {
    throw InputError("plant: limited actuators need limits (thrust and elevator)");
  }
}

}  // namespace

Plant::Plant(const AircraftData& aircraft, Actuators actuators,
             std::shared_ptr<const WindField> gusts)
    : model_(scale(aircraft)),
      actuators_(actuators),
      aircraft_(aircraft),
      elevator_(ElevatorMap(aircraft)),
      gusts_(std::move(gusts)) {
  // Without limits of its own the run reports against the aircraft file's, when it has them.
  if (!actuators_.limits && aircraft.actuators) {
    actuators_.limits = actuator_limits(*aircraft.actuators);
  }
  check_actuators(actuators_);
}

Plant::Plant(const ScaledModel& model, Actuators actuators, std::shared_ptr<const WindField> gusts)
    : model_(model), actuators_(actuators), gusts_(std::move(gusts)) {
  if (model.slips.any()) {
    // The aircraft flies eqs (6)-(10) as derived; the printed slips are the controller's.
    throw InputError(fmt::format(
        "plant: a model with printed equation slips ({}) is a controller-side model; the plant "
        "always integrates the derived eqs (6)-(10)",
        describe(model.slips)));
  }
  check_actuators(actuators_);
  if (actuators_.mode == ActuatorMode::limited) {
    throw InputError(
        "plant: limited actuators need the aircraft data (the elevator angle is not known from "
        "the scaled model alone)");
  }
}

std::size_t Plant::actuator_state_size() const {
  if (actuators_.mode != ActuatorMode::limited || !actuators_.dynamics) return 0;
  const ActuatorLimits& l = *actuators_.limits;
  return (l.engine_time_constant_s > 0.0 ? 1 : 0) + (l.elevator_time_constant_s > 0.0 ? 1 : 0);
}

double Plant::saturated_thrust(double commanded) const {
  const ActuatorLimits& l = *actuators_.limits;
  return std::clamp(commanded, l.thrust_to_weight_min, l.thrust_to_weight_max);
}

double Plant::saturated_elevator(double commanded) const {
  const double limit = actuators_.limits->elevator_max_rad;
  return std::clamp(commanded, -limit, limit);
}

std::vector<double> Plant::initial_actuator_state(const Measurement& s,
                                                  const Controls& commanded) const {
  std::vector<double> state;
  if (actuator_state_size() == 0) return state;
  // The actuators start where the commanded controls at t0 (within the limits) put them.
  const ActuatorLimits& l = *actuators_.limits;
  const double thrust = saturated_thrust(commanded.u_x);
  if (l.engine_time_constant_s > 0.0) state.push_back(thrust);
  if (l.elevator_time_constant_s > 0.0) {
    state.push_back(saturated_elevator(elevator_->deflection(model_, s, {thrust, commanded.u_m})));
  }
  return state;
}

Controls Plant::applied_controls(const Measurement& s, const Controls& commanded,
                                 std::span<const double> actuator_state,
                                 std::span<double> actuator_derivative) const {
  if (actuators_.mode == ActuatorMode::ideal) return commanded;
  const ActuatorLimits& l = *actuators_.limits;
  const bool dynamic = actuators_.dynamics;
  std::size_t next = 0;
  Controls applied;
  const double thrust_target = saturated_thrust(commanded.u_x);
  if (dynamic && l.engine_time_constant_s > 0.0) {
    applied.u_x = actuator_state[next];
    actuator_derivative[next] = (thrust_target - applied.u_x) / l.engine_time_constant_s;
    ++next;
  } else {
    applied.u_x = thrust_target;
  }
  // The elevator angle the commanded moment needs with the thrust that acts.
  const double wanted = elevator_->deflection(model_, s, {applied.u_x, commanded.u_m});
  const double elevator_target = saturated_elevator(wanted);
  if (dynamic && l.elevator_time_constant_s > 0.0) {
    const double angle = actuator_state[next];
    double rate = (elevator_target - angle) / l.elevator_time_constant_s;
    if (l.elevator_rate_max_radps > 0.0) {
      rate = std::clamp(rate, -l.elevator_rate_max_radps, l.elevator_rate_max_radps);
    }
    actuator_derivative[next] = rate;
    applied.u_m = elevator_->pitch_acceleration_for(model_, s, applied.u_x, angle);
  } else if (elevator_target != wanted) {
    applied.u_m = elevator_->pitch_acceleration_for(model_, s, applied.u_x, elevator_target);
  } else {
    applied.u_m = commanded.u_m;  // within the limit: the moment acts as commanded
  }
  return applied;
}

Measurement Plant::air_relative(double t, const Measurement& inertial) const {
  using namespace state_index;
  const GustVelocity wind = gusts_->at(t);
  const State& s = inertial.state;
  Measurement air{s, flight_path_of(s[x_dot] - wind.u_mps / model_.g,
                                    s[z_dot] - wind.w_mps / model_.g, s[theta])};
  if (!(air.path.v > 0.0) || !std::isfinite(air.path.v)) {
    throw TransformError(fmt::format(
        "airspeed relative to the air v = {} is not positive at t = {} s (gust u {} m/s, w {} m/s)",
        air.path.v, t, wind.u_mps, wind.w_mps));
  }
  return air;
}

bool Plant::within_limits(const Measurement& s, const Controls& commanded) const {
  if (!actuators_.limits || !elevator_) return false;
  if (saturated_thrust(commanded.u_x) != commanded.u_x) return false;
  const double wanted = elevator_->deflection(model_, s, commanded);
  return saturated_elevator(wanted) == wanted;
}

double Plant::elevator_deflection(const Measurement& s, const Controls& u) const {
  if (!elevator_) return std::numeric_limits<double>::quiet_NaN();
  return elevator_->deflection(model_, s, u);
}

}  // namespace ctol
