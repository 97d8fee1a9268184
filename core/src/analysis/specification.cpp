#include "ctol/analysis/specification.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/analysis/flight_quantities.hpp"
#include "ctol/reference/terrain_command.hpp"

namespace ctol {

namespace {

constexpr double degrees_per_radian = 180.0 / std::numbers::pi;

// ---- reading ------------------------------------------------------------------------------------

std::string path_of(std::string_view where, std::string_view key) {
  return fmt::format("{}.{}", where, key);
}

void refuse_unknown_keys(const nlohmann::json& object, std::string_view where,
                         std::initializer_list<std::string_view> known) {
  for (const auto& [key, value] : object.items()) {
    if (std::find(known.begin(), known.end(), key) == known.end()) {
      std::string names;
      for (std::string_view name : known)
        names += fmt::format("{}'{}'", names.empty() ? "" : ", ", name);
      throw InputError(fmt::format("{}: unknown key (known: {})", path_of(where, key), names));
    }
  }
}

void require_object(const nlohmann::json& value, std::string_view where) {
  if (!value.is_object()) {
    throw InputError(fmt::format("{}: must be an object, not {}", where, value.type_name()));
  }
}

// A finite number from low (or above it, when `low_excluded`) to high, named by its JSON path; the
// message says which ends are allowed.
double number_in(const nlohmann::json& value, const std::string& where, double low, double high,
                 bool low_excluded = false) {
  if (!value.is_number()) {
    throw InputError(fmt::format("{}: must be a number, not {}", where, value.type_name()));
  }
  const double x = value.get<double>();
  const bool above_low = low_excluded ? x > low : x >= low;
  if (!std::isfinite(x) || !above_low || x > high) {
    throw InputError(fmt::format("{} = {}: must be {} {} and at most {}", where, x,
                                 low_excluded ? "above" : "at least", low, high));
  }
  return x;
}

double positive_number(const nlohmann::json& value, const std::string& where, double high) {
  return number_in(value, where, 0.0, high, true);
}

RangeLimit range_from_json(const nlohmann::json& value, const std::string& where, double low,
                           double high) {
  require_object(value, where);
  refuse_unknown_keys(value, where, {"min", "max", "source"});
  RangeLimit range;
  if (value.contains("min")) range.min = number_in(value["min"], where + ".min", low, high);
  if (value.contains("max")) range.max = number_in(value["max"], where + ".max", low, high);
  if (!range.min && !range.max) {
    throw InputError(fmt::format("{}: needs 'min', 'max' or both", where));
  }
  if (range.min && range.max && !(*range.min < *range.max)) {
    throw InputError(fmt::format("{}: min {} must be below max {}", where, *range.min, *range.max));
  }
  if (value.contains("source")) {
    if (!value["source"].is_string()) {
      throw InputError(
          fmt::format("{}.source: must be a string, not {}", where, value["source"].type_name()));
    }
    range.source = value["source"].get<std::string>();
  }
  return range;
}

// The quantities a range may limit, with the interval its bounds must lie in (what a value of
// that quantity can physically be; a bound outside is a typo or a unit slip).
struct RangeField {
  const char* key;
  std::optional<RangeLimit> Specification::*member;
  double low, high;
  const char* unit;
};
constexpr std::array range_fields{
    RangeField{"angle_of_attack_deg", &Specification::angle_of_attack_deg, -90.0, 90.0, "deg"},
    RangeField{"normal_load_factor_g", &Specification::normal_load_factor_g, -20.0, 20.0, "g"},
    RangeField{"pitch_deg", &Specification::pitch_deg, -90.0, 90.0, "deg"},
    RangeField{"thrust_to_weight", &Specification::thrust_to_weight, 0.0, 10.0, "1"},
    RangeField{"elevator_deg", &Specification::elevator_deg, -90.0, 90.0, "deg"},
    RangeField{"elevator_rate_degps", &Specification::elevator_rate_degps, -1000.0, 1000.0,
               "deg/s"},
    RangeField{"height_above_ground_m", &Specification::height_above_ground_m, -1e4, 1e4, "m"},
};

constexpr double max_error_bound_m = 1e6;
constexpr double max_settling_time_s = 1e6;

nlohmann::json to_json(const RangeLimit& range) {
  nlohmann::json j = nlohmann::json::object();
  if (range.min) j["min"] = *range.min;
  if (range.max) j["max"] = *range.max;
  if (!range.source.empty()) j["source"] = range.source;
  return j;
}

}  // namespace

Specification specification_from_json(const nlohmann::json& document, std::string_view where) {
  const std::string at(where);
  require_object(document, at);
  refuse_unknown_keys(document, at,
                      {"description", "max_total_error_m", "settled_error", "angle_of_attack_deg",
                       "normal_load_factor_g", "pitch_deg", "thrust_to_weight", "elevator_deg",
                       "elevator_rate_degps", "height_above_ground_m"});
  Specification spec;
  if (document.contains("description")) {
    if (!document["description"].is_string()) {
      throw InputError(fmt::format("{}.description: must be a string, not {}", at,
                                   document["description"].type_name()));
    }
    spec.description = document["description"].get<std::string>();
  }
  if (document.contains("max_total_error_m")) {
    spec.max_total_error_m = positive_number(document["max_total_error_m"],
                                             path_of(at, "max_total_error_m"), max_error_bound_m);
  }
  if (document.contains("settled_error")) {
    const nlohmann::json& settled = document["settled_error"];
    const std::string here = path_of(at, "settled_error");
    require_object(settled, here);
    refuse_unknown_keys(settled, here, {"after_s", "max_total_error_m"});
    for (const char* key : {"after_s", "max_total_error_m"}) {
      if (!settled.contains(key)) throw InputError(fmt::format("{}.{}: missing", here, key));
    }
    spec.settled_error = SettledErrorLimit{
        number_in(settled["after_s"], here + ".after_s", 0.0, max_settling_time_s),
        positive_number(settled["max_total_error_m"], here + ".max_total_error_m",
                        max_error_bound_m)};
  }
  for (const RangeField& field : range_fields) {
    if (document.contains(field.key)) {
      spec.*field.member =
          range_from_json(document[field.key], path_of(at, field.key), field.low, field.high);
    }
  }
  return spec;
}

nlohmann::json to_json(const Specification& spec) {
  nlohmann::json j = nlohmann::json::object();
  if (!spec.description.empty()) j["description"] = spec.description;
  if (spec.max_total_error_m) j["max_total_error_m"] = *spec.max_total_error_m;
  if (spec.settled_error) {
    j["settled_error"] = {{"after_s", spec.settled_error->after_s},
                          {"max_total_error_m", spec.settled_error->max_total_error_m}};
  }
  for (const RangeField& field : range_fields) {
    if (const auto& range = spec.*field.member) j[field.key] = to_json(*range);
  }
  return j;
}

// ---- verdicts
// ------------------------------------------------------------------------------------

const char* to_string(Verdict verdict) {
  return enum_name(kVerdictNames, verdict);
}

std::vector<Verdict> all_verdicts() {
  return enum_values(kVerdictNames);
}

Verdict verdict_from_string(std::string_view name) {
  return enum_from_name(kVerdictNames, name, "verdict");
}

bool is_failure_class(Verdict verdict) {
  return is_failure_class(ending_of(verdict));
}

Verdict verdict_of(SimulationFailure failure) {
  return static_cast<Verdict>(run_ending_of(failure));
}

// ---- margins ------------------------------------------------------------------------------------

namespace {

// The margin of one bound over a run: the worst of the samples it judges.
class MarginTracker {
 public:
  MarginTracker(std::string limit, std::string unit, double bound, bool upper, double scale)
      : upper_(upper), scale_(scale) {
    result_.limit = std::move(limit);
    result_.unit = std::move(unit);
    result_.bound = bound;
  }
  void add(double t, double value) {
    double margin = upper_ ? result_.bound - value : value - result_.bound;
    // A quantity that is not defined there (NaN) is never within a limit.
    if (std::isnan(margin)) margin = -std::numeric_limits<double>::infinity();
    if (!judged_ || margin < result_.margin) {
      judged_ = true;
      result_.margin = margin;
      result_.worst_time_s = t;
      result_.worst_value = value;
    }
  }
  LimitMargin result() const {
    LimitMargin r = result_;
    r.relative_margin = r.margin / scale_;
    return r;
  }

 private:
  LimitMargin result_;
  bool upper_;
  double scale_;
  bool judged_ = false;
};

double scale_of(const RangeLimit& range, double bound) {
  if (range.min && range.max) return *range.max - *range.min;
  return bound != 0.0 ? std::abs(bound) : 1.0;
}

// The value one bound judges at sample i, in the bound's units; none where it judges nothing.
using SampleValue = std::function<std::optional<double>(std::size_t i, const FlightQuantities& q)>;

struct Judge {
  MarginTracker tracker;
  SampleValue value;
  bool uses_flight_quantities = true;  // false: value reads the samples alone
};

// A value within kRoundOffDeg of a limit of `range` is that limit.
double at_limit_within_round_off(double value, const RangeLimit& range) {
  constexpr double kRoundOffDeg = 1e-9;
  for (const std::optional<double>& limit : {range.min, range.max}) {
    if (limit && std::abs(value - *limit) <= kRoundOffDeg) return *limit;
  }
  return value;
}

void add_range(std::vector<Judge>& judges, const std::string& key,
               const std::optional<RangeLimit>& range, const char* unit, const SampleValue& value) {
  if (!range) return;
  if (range->min) {
    judges.push_back(
        {MarginTracker(key + ".min", unit, *range->min, false, scale_of(*range, *range->min)),
         value});
  }
  if (range->max) {
    judges.push_back(
        {MarginTracker(key + ".max", unit, *range->max, true, scale_of(*range, *range->max)),
         value});
  }
}

std::vector<Judge> judges_of(const Specification& spec, const SimulationResult& result,
                             const TerrainCommand* terrain) {
  const std::vector<TrajectorySample>& s = result.samples;
  const double g = result.g;
  std::vector<Judge> judges;
  if (const auto& bound = spec.max_total_error_m) {
    judges.push_back({MarginTracker("max_total_error_m", "m", *bound, true, *bound),
                      [&s, g](std::size_t i, const FlightQuantities&) -> std::optional<double> {
                        return total_error_m(s[i], g);
                      },
                      false});
  }
  if (const auto& settled = spec.settled_error) {
    const double after = settled->after_s, bound = settled->max_total_error_m;
    judges.push_back({MarginTracker("settled_error.max_total_error_m", "m", bound, true, bound),
                      [&s, g, after](std::size_t i, const FlightQuantities&) {
                        return s[i].t >= after ? std::optional(total_error_m(s[i], g))
                                               : std::nullopt;
                      },
                      false});
  }
  using Q = const FlightQuantities&;
  add_range(judges, "angle_of_attack_deg", spec.angle_of_attack_deg, "deg",
            [](std::size_t, Q q) { return q.angle_of_attack_rad * degrees_per_radian; });
  add_range(judges, "normal_load_factor_g", spec.normal_load_factor_g, "g",
            [](std::size_t, Q q) { return q.load_factor_g; });
  add_range(judges, "pitch_deg", spec.pitch_deg, "deg",
            [](std::size_t, Q q) { return q.pitch_rad * degrees_per_radian; });
  add_range(judges, "thrust_to_weight", spec.thrust_to_weight, "1",
            [](std::size_t, Q q) { return q.thrust_to_weight; });
  // The elevator is recomputed from the acting moment (the elevator map and its inverse, an
  // affine solve): a saturated elevator comes back within about 1e-14 deg of its travel, and
  // that round-off is not a violation of the limit it was clipped to.
  add_range(judges, "elevator_deg", spec.elevator_deg, "deg",
            [range = spec.elevator_deg](std::size_t, Q q) {
              return at_limit_within_round_off(q.elevator_rad * degrees_per_radian, *range);
            });
  // Backward differences of the sampled angle, at the later sample, as ActuatorReport takes them.
  add_range(judges, "elevator_rate_degps", spec.elevator_rate_degps, "deg/s",
            [&s](std::size_t i, Q) -> std::optional<double> {
              if (i == 0) return std::nullopt;
              return (s[i].elevator_rad - s[i - 1].elevator_rad) / (s[i].t - s[i - 1].t) *
                     degrees_per_radian;
            });
  if (terrain) {
    add_range(judges, "height_above_ground_m", spec.height_above_ground_m, "m",
              [&s, g, terrain](std::size_t i, Q) -> std::optional<double> {
                return s[i].state[state_index::z] * g -
                       terrain->ground_z_m(s[i].state[state_index::x] * g);
              });
  }
  return judges;
}

SpecificationEvaluation evaluate_along(const Specification& spec, const SimulationResult& result,
                                       const Plant& plant, const TerrainCommand* terrain) {
  const std::vector<TrajectorySample>& samples = result.samples;
  if (spec.height_above_ground_m && !terrain) {
    throw InputError(
        "spec.height_above_ground_m: the run's command has no ground (only a terrain command "
        "has)");
  }
  if ((spec.elevator_deg || spec.elevator_rate_degps) && !plant.knows_elevator()) {
    throw InputError(
        "spec.elevator_deg / spec.elevator_rate_degps: the plant does not know its elevator (it "
        "was built from a scaled model without aircraft data)");
  }
  if (spec.settled_error && !result.failure && !samples.empty() &&
      samples.back().t < spec.settled_error->after_s) {
    throw InputError(fmt::format("spec.settled_error.after_s = {} s: the run ends at {} s",
                                 spec.settled_error->after_s, samples.back().t));
  }
  std::vector<Judge> judges = judges_of(spec, result, terrain);
  // A sample's flight quantities (its flight path, lift, drag and elevator) only when a judge
  // reads them: a specification of tracking errors alone needs none.
  const bool needs_quantities = std::any_of(
      judges.begin(), judges.end(), [](const Judge& j) { return j.uses_flight_quantities; });
  for (std::size_t i = 0; i < samples.size() && !judges.empty(); ++i) {
    FlightQuantities q;
    if (needs_quantities) {
      q = flight_quantities(plant, samples[i]);
    } else {
      q.t_s = samples[i].t;
    }
    for (Judge& judge : judges) {
      if (const std::optional<double> value = judge.value(i, q)) judge.tracker.add(q.t_s, *value);
    }
  }
  SpecificationEvaluation evaluation;
  std::string violated;
  for (const Judge& judge : judges) {
    const LimitMargin margin = judge.tracker.result();
    if (margin.violated()) {
      violated += fmt::format("{}{} by {:.4g} {} at t = {:.2f} s", violated.empty() ? "" : "; ",
                              margin.limit, -margin.margin, margin.unit, margin.worst_time_s);
    }
    evaluation.margins.push_back(margin);
  }
  if (result.failure) {
    evaluation.verdict = verdict_of(result.failure->kind);
    evaluation.message = result.failure->message;
    evaluation.failed_at_s = result.failure->time_s;
  } else if (!violated.empty()) {
    evaluation.verdict = Verdict::fail;
    evaluation.message = "violated: " + violated;
  }
  return evaluation;
}

}  // namespace

SpecificationEvaluation evaluate(const Specification& spec, const SimulationResult& result,
                                 const Plant& plant) {
  return evaluate_along(spec, result, plant, nullptr);
}

SpecificationEvaluation evaluate(const Specification& spec, const SimulationResult& result,
                                 const Plant& plant, const Command& command) {
  return evaluate_along(spec, result, plant, dynamic_cast<const TerrainCommand*>(&command));
}

SpecificationEvaluation evaluation_without_run(Verdict failure_class, std::string message) {
  if (!is_failure_class(failure_class)) {
    throw InputError(
        fmt::format("a run that never started cannot be '{}'", to_string(failure_class)));
  }
  SpecificationEvaluation evaluation;
  evaluation.verdict = failure_class;
  evaluation.message = std::move(message);
  return evaluation;
}

const LimitMargin* SpecificationEvaluation::worst() const {
  const LimitMargin* worst = nullptr;
  for (const LimitMargin& m : margins) {
    if (std::isnan(m.relative_margin)) continue;
    if (!worst || m.relative_margin < worst->relative_margin) worst = &m;
  }
  return worst;
}

nlohmann::json to_json(const LimitMargin& m) {
  return {{"limit", m.limit},
          {"unit", m.unit},
          {"bound", m.bound},
          {"margin", number_or_null(m.margin)},
          {"worst_time_s", number_or_null(m.worst_time_s)},
          {"worst_value", number_or_null(m.worst_value)},
          {"relative_margin", number_or_null(m.relative_margin)}};
}

nlohmann::json to_json(const SpecificationEvaluation& evaluation) {
  nlohmann::json margins = nlohmann::json::array();
  for (const LimitMargin& m : evaluation.margins) margins.push_back(to_json(m));
  return {{"verdict", to_string(evaluation.verdict)},
          {"message", evaluation.message},
          {"failed_at_s", evaluation.failed_at_s ? nlohmann::json(*evaluation.failed_at_s)
                                                 : nlohmann::json(nullptr)},
          {"margins", margins}};
}

}  // namespace ctol
