#include "ctol/reference/commands.hpp"

#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/reference/command_registry.hpp"
#include "ctol/reference/manoeuvre_limits.hpp"

namespace ctol {

// One division and products: a command is scaled at every evaluation of a controller.
CommandPoint scaled(const CommandPoint& c, double g) {
  const double r = 1.0 / g;
  return {c.x * r, c.x_dot * r, c.x_ddot * r, c.z * r, c.z_dot * r, c.z_ddot * r};
}

CommandHigherDerivatives scaled(const CommandHigherDerivatives& c, double g) {
  const double r = 1.0 / g;
  return {c.x_dddot * r, c.x_ddddot * r, c.z_dddot * r, c.z_ddddot * r};
}

CommandHigherDerivatives Command::higher_derivatives(double) const {
  throw InputError(
      "this command gives no third and fourth derivatives (a controller of relative degree 4 "
      "needs them): implement Command::higher_derivatives");
}

LevelFlight::LevelFlight(double speed_mps) : speed_(speed_mps) {
  if (!(speed_mps > 0.0) || !std::isfinite(speed_mps)) {
    throw InputError(fmt::format("level flight: speed {} m/s must be positive", speed_mps));
  }
}

CommandPoint LevelFlight::at(double t) const {
  return {speed_ * t, speed_, 0.0, 0.0, 0.0, 0.0};
}

nlohmann::json LevelFlight::describe() const {
  return {{"type", "level_flight"}, {"speed_mps", speed_}};
}

NoeParameters paper_noe_scaled_to(double speed_mps) {
  const NoeParameters paper;
  const double ratio = speed_mps / paper.speed_mps;
  return {.speed_mps = speed_mps,
          .height_m = paper.height_m * ratio * ratio,
          .duration_s = paper.duration_s * ratio,
          .speed_before_mps = speed_mps};
}

NoeManeuver::NoeManeuver(NoeParameters p) : parameters_(p) {
  auto require_positive = [](double value, const char* name) {
    if (!(value > 0.0) || !std::isfinite(value)) {
      throw InputError(fmt::format("NOE manoeuvre: {} = {} must be positive", name, value));
    }
  };
  require_positive(p.speed_mps, "speed_mps");
  require_positive(p.speed_before_mps, "speed_before_mps");
  require_positive(p.duration_s, "duration_s");
  if (!std::isfinite(p.height_m)) throw InputError("NOE manoeuvre: height_m must be finite");
}

// Eq (43).
CommandPoint NoeManeuver::at(double t) const {
  const NoeParameters& p = parameters_;
  CommandPoint c;
  const double speed = t < 0.0 ? p.speed_before_mps : p.speed_mps;
  c.x = speed * t;
  c.x_dot = speed;
  if (t >= 0.0 && t < p.duration_s) {  // right-continuous at the jumps of z_c''
    const double omega = 2.0 * std::numbers::pi / p.duration_s;
    const double half = 0.5 * p.height_m;
    const double s = std::sin(omega * t), co = std::cos(omega * t);
    c.z = half * (1.0 - co);
    c.z_dot = half * omega * s;
    c.z_ddot = half * omega * omega * co;
  }
  return c;
}

// Eq (43) differentiated twice more: z_c^(3) = -(H/2) w^3 sin(w t), z_c^(4) = -(H/2) w^4 cos(w t).
CommandHigherDerivatives NoeManeuver::higher_derivatives(double t) const {
  const NoeParameters& p = parameters_;
  CommandHigherDerivatives c;
  if (t >= 0.0 && t < p.duration_s) {
    const double omega = 2.0 * std::numbers::pi / p.duration_s;
    const double half = 0.5 * p.height_m;
    c.z_dddot = -half * omega * omega * omega * std::sin(omega * t);
    c.z_ddddot = -half * omega * omega * omega * omega * std::cos(omega * t);
  }
  return c;
}

std::vector<double> NoeManeuver::breakpoints() const {
  return {0.0, parameters_.duration_s};
}

nlohmann::json NoeManeuver::describe() const {
  const NoeParameters& p = parameters_;
  return {{"type", "noe_maneuver"},
          {"equation", "z_c = (H/2)(1 - cos(2 pi t/T)) on [0, T], eq (43)"},
          {"speed_mps", p.speed_mps},
          {"height_m", p.height_m},
          {"duration_s", p.duration_s},
          {"speed_before_mps", p.speed_before_mps}};
}

}  // namespace ctol

// ---- the command by name: "noe" -----------------------------------------------------------
namespace ctol {
namespace {

std::shared_ptr<const Command> make_noe(const nlohmann::json& p, const CommandContext&) {
  return std::make_shared<const NoeManeuver>(
      NoeParameters{.speed_mps = p["speed_mps"].get<double>(),
                    .height_m = p["height_m"].get<double>(),
                    .duration_s = p["duration_s"].get<double>(),
                    .speed_before_mps = p["speed_before_mps"].get<double>()});
}

}  // namespace

CTOL_REGISTER(CommandRegistry,
              {.name = "noe",
               .summary = "nap-of-the-earth manoeuvre of eq (43): z_c = (H/2)(1 - cos(2 pi t/T)) "
                          "on [0, T], x_c = V t",
               .parameters = {{.name = "height_m",
                               .default_value = 250.0,
                               .description = "peak height H, m",
                               .minimum = -kMaxHeightM,
                               .maximum = kMaxHeightM},
                              {.name = "duration_s",
                               .default_value = 120.0,
                               .description = "duration T, s",
                               .minimum = 0.0,
                               .maximum = kMaxDurationS,
                               .minimum_excluded = true},
                              {.name = "speed_mps",
                               .default_value = 130.0,
                               .description = "speed V from t = 0 on, m/s",
                               .minimum = 0.0,
                               .maximum = 1e3,
                               .minimum_excluded = true},
                              {.name = "speed_before_mps",
                               .default_value = 130.0,
                               .description = "speed before t = 0 (100 gives the speed step of "
                                              "Fig 2), m/s",
                               .minimum = 0.0,
                               .maximum = 1e3,
                               .minimum_excluded = true}},
               .make = make_noe,
               .rank = 10});

}  // namespace ctol
