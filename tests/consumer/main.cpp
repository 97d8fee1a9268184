// Uses the installed ctol core: the level trim at 130 m/s of the default DC-8, then 2 s of the
// closed loop from that trim under a level command. Exits 0 only if both are what they must be.
#include <cmath>
#include <cstdio>
#include <memory>

// The umbrella header: every installed header compiles in a program outside the suite.
#include "ctol/ctol.hpp"

int main() {
  const ctol::Plant plant(ctol::dc8_default());
  const ctol::ScaledModel& model = plant.model();
  const ctol::TrimPoint trim = ctol::trim_level_flight(model, 130.0);
  const auto command = std::make_shared<const ctol::LevelFlight>(130.0);
  const ctol::TrackingController controller(
      model, command, ctol::printed_gains_with_feedforward(),
      std::make_shared<const ctol::ConstantPitchReference>(trim.theta));
  ctol::SimulationOptions options;
  options.duration_s = 2.0;
  const ctol::SimulationResult result =
      ctol::simulate_closed_loop(plant, controller, trim.state, options);
  const ctol::TrajectorySample& last = result.samples.back();
  const double final_error_m = ctol::total_error_m(last, result.g);
  std::printf("trim theta at 130 m/s: %.6f rad; tracking error at t = %.2f s: %.3g m\n", trim.theta,
              last.t, final_error_m);
  // The default DC-8 is calibrated to trim at 0.0227 rad; from trim the loop must hold it.
  const bool sane = std::abs(trim.theta - 0.0227) < 1e-4 && std::abs(last.t - 2.0) < 1e-9 &&
                    std::isfinite(final_error_m) && final_error_m < 1e-6;
  return sane ? 0 : 1;
}
