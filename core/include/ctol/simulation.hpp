// Closed-loop simulation of eqs (6)-(8) under the tracking controller, with CVODE.
#pragma once

#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/ode_integrator.hpp"
#include "ctol/results_io.hpp"
#include "ctol/tracking_controller.hpp"

namespace ctol {

struct SimulationOptions {
  double start_s = 0.0;
  double duration_s = 120.0;
  double output_step_s = 0.01;  // fixed output grid
  OdeOptions ode;               // default rtol 1e-10, Adams, dense Newton
  // Divergence: the run stops with an error past these (SI).
  double max_abs_pitch_rad = 1.0;
  double max_tracking_error_m = 1000.0;
};

// One output sample: scaled state, controls and demand, and the command (SI).
struct TrajectorySample {
  double t = 0.0;
  State state;
  Controls controls;
  Demand demand;
  CommandPoint command;
};

struct SimulationResult {
  std::vector<TrajectorySample> samples;
  OdeStatistics statistics;
  double g = 0.0;
};

// Integrates from `initial_state` (scaled) at options.start_s. Throws SimulationError saying when
// and why (CVODE failure, non-finite state, transform error, divergence); nothing is written.
SimulationResult simulate_closed_loop(const TrackingController& controller,
                                      const State& initial_state,
                                      const SimulationOptions& options = {});

struct TrackingMetrics {
  double max_total_error_m = 0.0;  // max over the grid of sqrt(e_X^2 + e_Z^2)
  double max_abs_ex_m = 0.0;
  double max_abs_ez_m = 0.0;
  double time_of_max_total_error_s = 0.0;
  double max_abs_ux = 0.0;
  double max_abs_um = 0.0;
};
TrackingMetrics tracking_metrics(const SimulationResult& result);
nlohmann::json to_json(const TrackingMetrics& metrics);
nlohmann::json to_json(const OdeStatistics& statistics);

// Time, positions, commands, errors, total error, pitch, u_x = T/(mg) (thrust over weight), u_m,
// and the demand (v_x, v_z) in g; SI, with the units in the column names.
CsvTable trajectory_table(const SimulationResult& result);

}  // namespace ctol
