// Flight-envelope specifications and the verdict on a run: limits on what the true aircraft did
// (tracking error, angle of attack, normal load factor, pitch, thrust, elevator angle and rate),
// each optional, and for every limit a signed margin, the smallest distance to it over the run in
// its own units (negative: violated), with the time of its worst point. docs/specifications.md.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/analysis/run_ending.hpp"
#include "ctol/foundation/enum_names.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/reference/commands.hpp"
#include "ctol/simulation/simulation.hpp"

namespace ctol {

// Bounds on one quantity, each optional (at least one given), and where they come from
// ("assumed: ..." when they are assumed).
struct RangeLimit {
  std::optional<double> min;
  std::optional<double> max;
  std::string source;
};

// The total error allowed once the transient of the start has settled.
struct SettledErrorLimit {
  double after_s = 0.0;
  double max_total_error_m = 0.0;
};

struct Specification {
  std::string description;
  std::optional<double> max_total_error_m;  // sqrt(e_X^2 + e_Z^2) over the whole run
  std::optional<SettledErrorLimit> settled_error;
  std::optional<RangeLimit> angle_of_attack_deg;   // alpha = theta - gamma
  std::optional<RangeLimit> normal_load_factor_g;  // n_z, FlightQuantities::load_factor_g
  std::optional<RangeLimit> pitch_deg;             // theta
  std::optional<RangeLimit> thrust_to_weight;      // applied u_x = T/(m g)
  std::optional<RangeLimit> elevator_deg;          // applied elevator angle
  std::optional<RangeLimit> elevator_rate_degps;   // by differences of the sampled angle
  // Z - ground under X, for a terrain command (TerrainCommand::ground_z_m), the profile itself.
  std::optional<RangeLimit> height_above_ground_m;
};

// Strict: unknown keys, wrong types, non-finite or out-of-range values, a range with neither
// bound or with min >= max throw InputError naming the JSON path, e.g.
// "spec.angle_of_attack_deg.max". `where` is the path of `document` itself.
Specification specification_from_json(const nlohmann::json& document,
                                      std::string_view where = "spec");
nlohmann::json to_json(const Specification& specification);

// ---- the verdict on a run
// ------------------------------------------------------------------------

// How a run ended (RunEnding), judged against a specification: pass within its limits, fail
// beyond one; the failure classes are RunEnding's, named alike. A run always has a level trim
// here, so no_trim is no verdict.
enum class Verdict {
  pass = ending_value(RunEnding::within_limits),
  fail = ending_value(RunEnding::beyond_limits),
  diverged = ending_value(RunEnding::diverged),
  inversion_failed = ending_value(RunEnding::inversion_failed),
  transform_infeasible = ending_value(RunEnding::transform_infeasible),
  controller_error = ending_value(RunEnding::controller_error),
};
inline constexpr EnumNames<Verdict, 6> kVerdictNames = {{
    {Verdict::pass, "pass"},
    {Verdict::fail, "fail"},
    {Verdict::diverged, "diverged"},
    {Verdict::inversion_failed, "inversion_failed"},
    {Verdict::transform_infeasible, "transform_infeasible"},
    {Verdict::controller_error, "controller_error"},
}};
const char* to_string(Verdict verdict);
Verdict verdict_from_string(std::string_view name);  // UnknownNameError naming the known ones
std::vector<Verdict> all_verdicts();
constexpr RunEnding ending_of(Verdict verdict) {
  return static_cast<RunEnding>(verdict);
}
bool is_failure_class(Verdict verdict);  // neither pass nor fail: the run did not finish
// The verdict of a run that ended in `failure` (run_ending_of).
Verdict verdict_of(SimulationFailure failure);

struct LimitMargin {
  std::string limit;  // its JSON path in the specification, e.g. "angle_of_attack_deg.max"
  std::string unit;   // "m", "deg", "g", "1" (thrust-to-weight) or "deg/s"
  double bound = 0.0;
  // Over the samples: min of (bound - value) for an upper bound, of (value - bound) for a lower
  // one. Negative: violated. NaN: no sample to judge (a run that ended before the settling time).
  double margin = std::numeric_limits<double>::quiet_NaN();
  double worst_time_s = std::numeric_limits<double>::quiet_NaN();
  double worst_value = std::numeric_limits<double>::quiet_NaN();  // the quantity there
  // margin over the limit's scale: the width of the range when it has both bounds, else |bound|
  // (1 when that is 0), so that margins of different units can be ranked.
  double relative_margin = std::numeric_limits<double>::quiet_NaN();
  bool violated() const { return margin < 0.0; }
};

struct SpecificationEvaluation {
  Verdict verdict = Verdict::pass;
  std::vector<LimitMargin> margins;  // one per bound the specification sets, in a fixed order
  std::string message;               // the failure's message, or the violated limits; empty on pass
  std::optional<double> failed_at_s;  // when a run that did not finish stopped
  // The margin with the smallest relative_margin; nullptr when there is none to judge.
  const LimitMargin* worst() const;
};

// Judges a run of `plant` (the true aircraft; its model gives the forces) against `spec` on the
// samples of the run; a run that stopped early (result.failure) gets its failure class and the
// margins of the samples it has. Throws InputError when the spec limits the elevator of a plant
// that does not know it, or a finished run ends before the settling time, or limits the height
// above ground without a terrain command.
SpecificationEvaluation evaluate(const Specification& spec, const SimulationResult& result,
                                 const Plant& plant);
// The same, with the command the run tracked: a TerrainCommand gives the ground under the
// aircraft for `height_above_ground_m`.
SpecificationEvaluation evaluate(const Specification& spec, const SimulationResult& result,
                                 const Plant& plant, const Command& command);
// A run that never started (the inversion failed, the controller could not be built): the class
// and its message, no margins.
SpecificationEvaluation evaluation_without_run(Verdict failure_class, std::string message);

// {"verdict", "message", "failed_at_s", "margins": [{"limit", "unit", "bound", "margin",
// "worst_time_s", "worst_value", "relative_margin"}]}; NaN as null.
nlohmann::json to_json(const LimitMargin& margin);
nlohmann::json to_json(const SpecificationEvaluation& evaluation);

}  // namespace ctol
