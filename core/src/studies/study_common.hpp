// What the envelope and robustness studies share, private to the core: settings round-tripped
// through JSON bit for bit (the fingerprint of a merged study must equal its shards'), and the
// text of their tables.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/actuators.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol::study {

// A number a row leaves unknown (written as null).
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// In the units of ActuatorLimits (rad, not the degrees of to_json), so that reading back gives
// the same doubles.
inline nlohmann::json limits_to_json(const ActuatorLimits& l) {
  return {{"thrust_to_weight_max", l.thrust_to_weight_max},
          {"thrust_to_weight_min", l.thrust_to_weight_min},
          {"elevator_max_rad", l.elevator_max_rad},
          {"engine_time_constant_s", l.engine_time_constant_s},
          {"elevator_time_constant_s", l.elevator_time_constant_s},
          {"elevator_rate_max_radps", l.elevator_rate_max_radps}};
}

inline ActuatorLimits limits_from_json(const nlohmann::json& j) {
  ActuatorLimits l;
  l.thrust_to_weight_max = j.at("thrust_to_weight_max").get<double>();
  l.thrust_to_weight_min = j.at("thrust_to_weight_min").get<double>();
  l.elevator_max_rad = j.at("elevator_max_rad").get<double>();
  l.engine_time_constant_s = j.at("engine_time_constant_s").get<double>();
  l.elevator_time_constant_s = j.at("elevator_time_constant_s").get<double>();
  l.elevator_rate_max_radps = j.at("elevator_rate_max_radps").get<double>();
  validate(l);
  return l;
}

// A CSV field: the shortest text that reads back as the same double ("nan" when unknown).
inline std::string csv_number(double x) {
  return fmt::format("{}", x);
}

inline std::string csv_flag(const nlohmann::json& value) {
  return value.is_boolean() ? (value.get<bool>() ? "1" : "0") : "nan";
}

inline std::string csv_line(const std::vector<std::string>& fields) {
  return fmt::format("{}\n", fmt::join(fields, ","));
}

// The columns of one run in a table, and their values from its row entry (to_json(CaseOutcome)).
inline void add_run_columns(std::vector<std::string>& header, const std::string& run) {
  for (const char* c : {"_class", "_max_total_error_m", "_failed_at_s", "_feasible"}) {
    header.push_back(run + c);
  }
}

inline void add_run_fields(std::vector<std::string>& fields, const nlohmann::json& run) {
  fields.push_back(run.at("class").get<std::string>());
  fields.push_back(csv_number(number_at(run, "max_total_error_m")));
  fields.push_back(csv_number(number_at(run, "failed_at_s")));
  fields.push_back(csv_flag(run.at("feasible")));
}

// Counts of every class a study can give (`possible`, zeros included) among `classes`.
inline nlohmann::json class_counts(const std::vector<std::string>& classes,
                                   const std::vector<RunClass>& possible) {
  nlohmann::json counts;
  for (const RunClass c : possible) {
    counts[to_string(c)] = std::count(classes.begin(), classes.end(), to_string(c));
  }
  return counts;
}

}  // namespace ctol::study
