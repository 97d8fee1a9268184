// Closed-loop simulation: a plant (the true aircraft, eqs (6)-(8), and its actuators) under any
// controller, integrated together with the actuator and controller states by the integrator the
// options name (any registered one: integrator_registry.hpp; CVODE's Adams method by default).
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/control/controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/simulation/ode_integrator.hpp"

namespace ctol {

// What a run records at each output time.
enum class SampleRecord {
  // Everything in TrajectorySample: the controller, the actuators and the elevator map are
  // evaluated once more at each output.
  full,
  // t, the state, the command and the controller's own state only: what the tracking error
  // needs. Controls, demand and elevator angles stay NaN, pitch_reference_rad too.
  state,
};

struct SimulationOptions {
  double start_s = 0.0;
  double duration_s = 120.0;
  double output_step_s = 0.01;  // fixed output grid
  OdeOptions ode;               // default rtol 1e-10, Adams, dense Newton
  // Divergence: the run stops with an error past these (SI).
  double max_abs_pitch_rad = 1.0;
  double max_tracking_error_m = 1000.0;
  // On a failure mid-run (divergence, no physical controls, integrator failure): false throws
  // SimulationError; true ends the run there and returns the samples so far with `failure` set,
  // for studies where a method breaking down is the result.
  bool stop_at_failure = false;
  SampleRecord record = SampleRecord::full;
  // Watch, at every evaluation of the right-hand side and every output, whether the commanded
  // controls lay within the plant's limits (Plant::within_limits): the answer is
  // SimulationResult::within_limits / RunSummary::within_limits.
  bool watch_limits = false;
};

// One output sample: scaled state, controls and demand, and the command (SI).
struct TrajectorySample {
  double t = 0.0;
  State state;
  Controls controls;   // applied: what acts on the aircraft
  Controls commanded;  // what the controller asked for (equal with ideal actuators)
  Demand demand;
  CommandPoint command;
  double elevator_rad = std::numeric_limits<double>::quiet_NaN();  // of `controls`
  double elevator_commanded_rad = std::numeric_limits<double>::quiet_NaN();
  // The controller's pitch reference theta*(t); NaN when it has none.
  double pitch_reference_rad = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> controller_state;  // a dynamic controller's own state; empty otherwise
};

// Why and when a run with stop_at_failure ended early.
struct SimulationFailureReport {
  SimulationFailure kind = SimulationFailure::integrator;
  double time_s = 0.0;
  std::string message;
};

struct SimulationResult {
  std::vector<TrajectorySample> samples;
  OdeStatistics statistics;
  double g = 0.0;
  double output_step_s = 0.0;
  std::optional<SimulationFailureReport> failure;
  // With options.watch_limits: whether every evaluation asked for controls within the limits.
  std::optional<bool> within_limits;
};

// Integrates the plant from `initial_state` (scaled) at options.start_s under `controller`, the
// actuator states and the controller's own state alongside. Throws SimulationError saying when
// and why (the integrator's failure, non-finite state, transform error, divergence) unless
// options.stop_at_failure; InputError for bad options.
SimulationResult simulate_closed_loop(const Plant& plant, const Controller& controller,
                                      const State& initial_state,
                                      const SimulationOptions& options = {});

// The output grid of a run: start_s, start_s + output_step_s, ... up to start_s + duration_s.
std::vector<double> output_times(const SimulationOptions& options);

// The errors e_X = X - X_c, e_Z = Z - Z_c of a sample, in m.
double error_x_m(const TrajectorySample& sample, double g);
double error_z_m(const TrajectorySample& sample, double g);
// The total error sqrt(e_X^2 + e_Z^2), in m.
double total_error_m(const TrajectorySample& sample, double g);

struct TrackingMetrics {
  double max_total_error_m = 0.0;  // max over the grid of sqrt(e_X^2 + e_Z^2)
  double rms_total_error_m = 0.0;
  double max_abs_ex_m = 0.0;
  double max_abs_ez_m = 0.0;
  double time_of_max_total_error_s = 0.0;
  double max_abs_ux = 0.0;
  double max_abs_um = 0.0;
  // max |theta - theta*| over the samples where the controller has a reference (NaN if none).
  double max_pitch_deviation_rad = std::numeric_limits<double>::quiet_NaN();
};
TrackingMetrics tracking_metrics(const SimulationResult& result);
nlohmann::json to_json(const TrackingMetrics& metrics);
nlohmann::json to_json(const OdeStatistics& statistics);
nlohmann::json to_json(const SimulationFailureReport& failure);

// What the actuators did and how long the controller asked for more than they can give.
struct ActuatorReport {
  double peak_thrust_to_weight = 0.0;  // of the applied controls
  double min_thrust_to_weight = 0.0;
  double peak_elevator_rad = 0.0;  // NaN when the plant does not know its elevator
  // By differences of the sampled angle (output step): jumps at breakpoints show as rates.
  double peak_elevator_rate_radps = 0.0;
  // Seconds (samples x output step) in which the commanded controls lay beyond each limit.
  double seconds_thrust_above_max = 0.0;
  double seconds_thrust_below_min = 0.0;
  double seconds_elevator_beyond_max = 0.0;
  double seconds_elevator_rate_beyond_max = 0.0;  // only when the limits have a rate limit
  // No thrust or deflection limit touched. The rate limit is kept apart: a command whose z_c''
  // jumps (the NOE at its ends) asks for a jump of the elevator, i.e. an unbounded rate, from
  // every method; that says something of the command, not of the method.
  bool feasible = true;
  bool feasible_with_rate_limit = true;  // and no sampled rate beyond the rate limit either
};
ActuatorReport actuator_report(const SimulationResult& result, const ActuatorLimits& limits);
nlohmann::json to_json(const ActuatorReport& report);

// What a study reports of one run: its tracking metrics, what the actuators did, and whether and
// how it ended early. The pitch deviation is measured from the controller's theta* where it has
// one, else from `fallback_pitch_rad` (e.g. the level trim).
struct RunSummary {
  TrackingMetrics tracking;
  std::optional<ActuatorReport> actuators;  // when the plant has limits
  std::optional<SimulationFailureReport> failure;
  double simulated_s = 0.0;           // the time the run reached
  std::optional<bool> within_limits;  // as SimulationResult::within_limits
};
RunSummary summarize(const SimulationResult& result, const Plant& plant, double fallback_pitch_rad);
// The run of simulate_closed_loop(plant, controller, initial_state, options) summarized as it
// goes, without keeping its samples: the same numbers as summarize() of its result, bit for bit,
// for sweeps, where the samples' memory (about 230 bytes each) costs more than their arithmetic.
// options.record must be full (the summary reads the controls).
RunSummary simulate_summary(const Plant& plant, const Controller& controller,
                            const State& initial_state, const SimulationOptions& options,
                            double fallback_pitch_rad);
// max_total_error_m, rms_total_error_m, max_pitch_deviation_rad, peak_thrust_to_weight,
// min_thrust_to_weight, peak_elevator_deg, feasible, diverged_at_s (null when the run stayed
// bounded), divergence_reason (null likewise), failure_kind.
nlohmann::json to_json(const RunSummary& summary);

// Time, positions, commands, errors, total error, pitch, u_x = T/(mg) (thrust over weight), u_m,
// the demand (v_x, v_z) in g, then the elevator angle and the commanded controls; SI, with the
// units in the column names.
CsvTable trajectory_table(const SimulationResult& result);

}  // namespace ctol
