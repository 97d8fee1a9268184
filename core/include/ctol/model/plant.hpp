// The true aircraft a run integrates: its own scaled model (from its own aircraft file, which
// may differ from the one a controller was designed on) and its actuators.
#pragma once

#include <cstddef>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "ctol/model/actuators.hpp"
#include "ctol/model/dynamics.hpp"
#include "ctol/model/turbulence.hpp"

namespace ctol {

class Plant {
 public:
  // From aircraft data: eqs (6)-(10) of scale(aircraft), and the elevator angle of every control.
  // Limits not given in `actuators` are the aircraft file's "actuators" section, if it has one.
  // `gusts`: the turbulence it flies in (null: still air).
  explicit Plant(const AircraftData& aircraft, Actuators actuators = {},
                 std::shared_ptr<const WindField> gusts = nullptr);
  // From a scaled model alone (e.g. an eps = 0 approximation): no elevator angle is known, so
  // only ideal actuators are possible (InputError for `limited`). A model with printed
  // equation slips (model.slips) is refused with InputError: the plant is always eqs (6)-(10).
  explicit Plant(const ScaledModel& model, Actuators actuators = {},
                 std::shared_ptr<const WindField> gusts = nullptr);

  const ScaledModel& model() const { return model_; }
  const Actuators& actuators() const { return actuators_; }
  const std::optional<AircraftData>& aircraft() const { return aircraft_; }
  bool knows_elevator() const { return elevator_.has_value(); }
  const std::shared_ptr<const WindField>& gusts() const { return gusts_; }

  // In turbulence the forces act on the velocity relative to the air: the state (inertial,
  // for the kinematics) with the flight path (airspeed, flight-path angle, angle of attack) of
  // the inertial velocity minus the gusts at t. Only with gusts(); TransformError where the
  // airspeed is not positive.
  Measurement air_relative(double t, const Measurement& inertial) const;

  // Actuator states integrated with the aircraft's: the engine thrust u_x and the elevator angle
  // (in that order), present only with limited actuators that have dynamics.
  std::size_t actuator_state_size() const;
  std::vector<double> initial_actuator_state(const Measurement& plant,
                                             const Controls& commanded) const;

  // The controls that act when `commanded` is asked for: unchanged with ideal actuators;
  // saturated (thrust first, then the elevator angle that thrust implies) with limited ones, or
  // taken from the actuator states, whose derivatives go to `actuator_derivative`.
  Controls applied_controls(const Measurement& plant, const Controls& commanded,
                            std::span<const double> actuator_state,
                            std::span<double> actuator_derivative) const;

  // Whether a limited plant with these limits and no actuator dynamics would let `commanded`
  // act unchanged at this state: thrust and elevator angle within their limits, by the same
  // clamps as applied_controls. False without limits or without an elevator map.
  bool within_limits(const Measurement& plant, const Controls& commanded) const;

  // Elevator angle (rad) that gives these controls at this state; NaN when not known.
  double elevator_deflection(const Measurement& plant, const Controls& controls) const;
  double elevator_deflection(const State& state, const Controls& controls) const {
    return elevator_deflection(measure(state), controls);
  }

  // Eqs (6)-(8) of the plant.
  State derivative(const Measurement& plant, const Controls& applied) const {
    return state_derivative(model_, plant.state, plant.path, applied);
  }

 private:
  double saturated_thrust(double commanded) const;
  double saturated_elevator(double commanded) const;

  ScaledModel model_;
  Actuators actuators_;
  std::optional<AircraftData> aircraft_;
  std::optional<ElevatorMap> elevator_;
  std::shared_ptr<const WindField> gusts_;
};

}  // namespace ctol
