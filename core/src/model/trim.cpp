#include "ctol/model/trim.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/control_transform.hpp"

namespace ctol {

TrimPoint trim_level_flight(const ScaledModel& m, double airspeed_mps) {
  if (!(airspeed_mps > 0.0) || !std::isfinite(airspeed_mps)) {
    throw InputError(fmt::format("trim: airspeed {} m/s must be positive", airspeed_mps));
  }
  const double v = airspeed_mps / m.g;
  auto level_state = [v](double theta) {
    State s;
    s << 0.0, v, 0.0, 0.0, theta, 0.0;
    return s;
  };
  auto pitch_acceleration = [&](double theta) {
    return transform_controls(m, level_state(theta), Demand{}).u_m;
  };
  double low = -0.5, high = 0.5;
  double f_low = 0.0, f_high = 0.0;
  try {
    f_low = pitch_acceleration(low);
    f_high = pitch_acceleration(high);
  } catch (const TransformError& e) {
    throw InputError(fmt::format("trim: no level trim at {} m/s: {}", airspeed_mps, e.what()));
  }
  if (!(f_low * f_high < 0.0)) {
    throw InputError(fmt::format(
        "trim: no level trim at {} m/s with |theta| < 0.5 rad (u_m = {} and {} at the ends)",
        airspeed_mps, f_low, f_high));
  }
  // Bisection to the last bit: robust, and trim is computed once per design.
  while (true) {
    const double middle = 0.5 * (low + high);
    if (middle <= low || middle >= high) break;
    const double f_middle = pitch_acceleration(middle);
    if (f_middle == 0.0) {
      low = high = middle;
      break;
    }
    if ((f_middle < 0.0) == (f_low < 0.0)) {
      low = middle;
      f_low = f_middle;
    } else {
      high = middle;
    }
  }
  const double theta =
      std::abs(pitch_acceleration(low)) <= std::abs(pitch_acceleration(high)) ? low : high;
  TrimPoint trim;
  trim.airspeed_mps = airspeed_mps;
  trim.theta = theta;
  trim.state = level_state(theta);
  trim.controls = transform_controls(m, trim.state, Demand{});
  return trim;
}

}  // namespace ctol
