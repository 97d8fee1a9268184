// The extension point for control laws: a controller maps time, the plant's state and (for a
// dynamic controller) its own state to the controls (u_x, u_m), as a system with ports does in
// Drake. The simulation integrates the plant and the controller's state together; a controller
// never sees the integrator. docs/extending.md shows how to add one.
#pragma once

#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/model/control_transform.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// What a controller returns at one instant.
struct ControllerOutput {
  Controls controls;  // commanded (u_x, u_m), before the actuators act on them
  // The desired accelerations (x'', z'') in g behind the controls, for the logs; a controller
  // without such an outer loop reports what its controls give on its own design model.
  Demand demand;
  // The pitch the controls steer to at t, pitch_reference(t), where the controller computed it
  // for the controls anyway; NaN otherwise (the run's samples then ask pitch_reference(t)).
  double pitch_reference_rad = std::numeric_limits<double>::quiet_NaN();
};

class Controller {
 public:
  virtual ~Controller() = default;

  // A short identifier, e.g. "feedforward_feedback"; and what defines it, for the metrics.
  virtual std::string name() const = 0;
  virtual nlohmann::json parameters() const = 0;

  // The command it tracks: the tracking errors of a run are measured against it.
  virtual const Command& command() const = 0;
  // Instants where the controls jump (the integrator stops and restarts there).
  virtual std::vector<double> breakpoints() const { return command().breakpoints(); }

  // A dynamic controller has a state of its own, integrated with the plant's. Its size, and its
  // value at the start of a run given the plant's initial state. A static controller has none.
  virtual std::size_t state_size() const { return 0; }
  virtual std::vector<double> initial_state(double t0, const State& plant_state) const;

  // The controls at t. `command` is command().at(t) (SI), evaluated once by the caller for the
  // controller and for the run's tracking errors alike. `own_state` has state_size() entries; a
  // dynamic controller writes d/dt of its state into `own_state_derivative` (same size). May
  // throw TransformError (no physical controls for this state) or another ctol::Error.
  virtual ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                                    std::span<const double> own_state,
                                    std::span<double> own_state_derivative) const = 0;

  // The pitch the controller steers to at t (theta* with a feedforward), for the pitch-deviation
  // metric; `has_pitch_reference` is false when the method has none.
  virtual bool has_pitch_reference() const { return false; }
  virtual double pitch_reference(double t) const;

  // What the controller counted over the run it flew (e.g. an optimiser's solve times), for the
  // run's results; null when it counts nothing.
  virtual nlohmann::json run_statistics() const;

  // For a static controller: its output and the commanded controls at t, measuring the state
  // first. Throw InputError for a dynamic one.
  ControllerOutput output_for(double t, const State& plant_state) const;
  Controls controls(double t, const State& plant_state) const;
};

// Base of controllers without a state of their own: implement output().
class StaticController : public Controller {
 public:
  virtual ControllerOutput output(double t, const Measurement& plant,
                                  const CommandPoint& command) const = 0;
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double>, std::span<double>) const final {
    return output(t, plant, command);
  }
};

}  // namespace ctol
