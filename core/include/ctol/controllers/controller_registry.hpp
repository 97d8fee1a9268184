// Controllers by name: each controller type registers itself in its own source file under
// core/src/controllers/ with one statement,
//
//   CTOL_REGISTER(ControllerRegistry, {.name = "feedback_only", .summary = "...",
//                                      .parameters = {...}, .make = make_feedback_only});
//
// and appears in every program that takes methods (compare, --list-methods) with no other edit.
// docs/extending.md shows how to add one.
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/registry.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/model/trim.hpp"

namespace ctol {

// What one trial of a learning controller left: the tracking errors of a flight on the plant the
// scenario flies, sampled on the scenario's output grid.
struct TrialFlight {
  double start_s = 0.0;        // the first sample's time
  double output_step_s = 0.0;  // the grid's step
  double end_s = 0.0;          // the scenario's end: the grid has samples up to it
  // X - X_c and Z - Z_c (m) at start_s + k output_step_s, k = 0, 1, ...: to the end, or to the
  // failure of a flight that stopped early.
  std::vector<double> error_x_m;
  std::vector<double> error_z_m;
  std::optional<std::string> failure;  // why it stopped early (diverged, no physical controls)
  double failed_at_s = 0.0;
  // With limited actuators: whether every evaluation asked for controls within the limits.
  std::optional<bool> within_limits;
};

// Flies `controller` once on the scenario's plant (the flown aircraft, its actuators and its
// wind), from the scenario's start, for its duration, with its integrator. Throws what the start
// throws (an exact start's InversionError); a failure of the flight is data (TrialFlight).
using TrialRunner = std::function<TrialFlight(const Controller& controller)>;

// Limits of the specification on the flight (rad, g, thrust to weight); infinite where it sets
// none.
struct PlanningLimits {
  double angle_of_attack_min_rad = -std::numeric_limits<double>::infinity();
  double angle_of_attack_max_rad = std::numeric_limits<double>::infinity();
  double load_factor_min_g = -std::numeric_limits<double>::infinity();
  double load_factor_max_g = std::numeric_limits<double>::infinity();
  // Its limits on the thrust and the elevator angle, which may be tighter than the actuators'.
  double thrust_to_weight_min = -std::numeric_limits<double>::infinity();
  double thrust_to_weight_max = std::numeric_limits<double>::infinity();
  double elevator_min_rad = -std::numeric_limits<double>::infinity();
  double elevator_max_rad = std::numeric_limits<double>::infinity();
};

// What a controller is designed with: the scenario's design model and command, and what the
// scenario knows of the flight.
struct DesignContext {
  ScaledModel design_model{};
  std::shared_ptr<const Command> command{};
  double airspeed_mps = 130.0;  // the level speed of the design's trim and of the inversion
  // The flown aircraft's trim at the start, when the scenario starts in trim: a controller with
  // a state of its own (a thrust state, an integrator) may start from it.
  std::optional<TrimPoint> start_trim{};
  std::optional<ActuatorLimits> limits{};  // the plant's actuator limits, when it has them
  // The design aircraft's elevator angle behind a moment, for a controller that plans in
  // elevator angle; and the specification's limits on the state, for one that plans within them.
  std::optional<ElevatorMap> elevator{};
  PlanningLimits state_limits{};
  // The limits a limited plant saturates its controls to, whether the scenario overrides them
  // or they are the flown aircraft file's (`limits` holds only overrides); null when ideal.
  std::optional<ActuatorLimits> saturation{};
  // The stable inversion's theta* along the command, when already computed: shared by the runs
  // on one design model and command (it is the costly part). Null: a controller that needs it
  // computes it with `inversion`.
  std::shared_ptr<const BoundedPitchReference> feedforward{};
  InversionOptions inversion{};
  // Flies a trial on the plant the scenario flies, for a controller that learns from trials
  // (iterative_learning). Set by the scenario layer's design_context(); empty where no plant is
  // known (a context made in code), and a controller that needs it refuses with a DesignError.
  TrialRunner fly_trial{};
};

struct ControllerType {
  static constexpr const char* kind = "controller";
  std::string name{};
  std::string summary{};
  ParameterList parameters{};
  // Gets the parameters checked against `parameters`, every default filled in.
  std::function<std::unique_ptr<Controller>(const DesignContext&, const nlohmann::json&)> make{};
  int rank = 100;
  // True for a controller whose runs' step and evaluation counts depend on the BLAS that its
  // optimiser's linear algebra runs on (the reference BLAS or OpenBLAS, whichever provides
  // libblas.so.3): its errors and margins agree to their printed digits, its counts do not
  // (scoreboard tables mark them with '~').
  bool counts_depend_on_blas = false;
};

using ControllerRegistry = Registry<ControllerType>;

// Builds a controller in a design context: a registered controller with its parameters bound, or
// a controller of outside code.
using ControllerFactory = std::function<std::unique_ptr<Controller>(const DesignContext&)>;

// The controller `name` designed in `context` with `parameters` (path: their JSON path, for
// errors). Throws InputError for an unknown name, ParameterError for a bad parameter, and what
// the design throws (InversionError, DesignError).
std::unique_ptr<Controller> make_controller(const std::string& name, const DesignContext& context,
                                            const nlohmann::json& parameters,
                                            const std::string& path = "parameters");

// The parameters eps1, beta1, beta2 (the x loop of eq (25)) and k (the pitch loop of eq (26)),
// with `defaults`; and the gains they give. For the controllers built on TrackingController.
ParameterList feedback_gain_parameters(const FeedbackGains& defaults);
FeedbackGains feedback_gains_from(const nlohmann::json& parameters);

// The design's level trim theta at the context's airspeed, as a constant theta*.
std::shared_ptr<const ConstantPitchReference> trim_pitch_reference(const DesignContext& context);

// The context's feedforward, or the stable inversion (Picard) computed now.
std::shared_ptr<const BoundedPitchReference> feedforward_of(const DesignContext& context);

}  // namespace ctol
