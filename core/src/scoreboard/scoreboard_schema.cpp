// The scoreboard's schema, version 1 (docs/scoreboard.md): a row as JSON and back, the CSV, the
// Markdown table, the figure's cells, and the comparison of a re-run with its record.
#include <cmath>
#include <mutex>
#include <optional>
#include <string_view>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scoreboard/scoreboard.hpp"
#include "scoreboard_cell.hpp"

namespace ctol {
namespace {

using nlohmann::json;
using Violations = std::vector<ScoreboardViolation>;

// The number fields of a row, in the schema's order (the CSV's too).
struct NumberField {
  const char* name;
  double ScoreboardRow::*member;
};
constexpr NumberField kNumberFields[] = {
    {"failed_at_s", &ScoreboardRow::failed_at_s},
    {"worst_margin", &ScoreboardRow::worst_margin},
    {"worst_relative_margin", &ScoreboardRow::worst_relative_margin},
    {"simulated_s", &ScoreboardRow::simulated_s},
    {"max_total_error_m", &ScoreboardRow::max_total_error_m},
    {"rms_total_error_m", &ScoreboardRow::rms_total_error_m},
    {"peak_thrust_to_weight", &ScoreboardRow::peak_thrust_to_weight},
    {"min_thrust_to_weight", &ScoreboardRow::min_thrust_to_weight},
    {"peak_elevator_deg", &ScoreboardRow::peak_elevator_deg},
    {"peak_elevator_rate_degps", &ScoreboardRow::peak_elevator_rate_degps},
    {"min_angle_of_attack_deg", &ScoreboardRow::min_angle_of_attack_deg},
    {"max_angle_of_attack_deg", &ScoreboardRow::max_angle_of_attack_deg},
    {"min_load_factor_g", &ScoreboardRow::min_load_factor_g},
    {"max_load_factor_g", &ScoreboardRow::max_load_factor_g},
    {"cpu_time_s", &ScoreboardRow::cpu_time_s},
};

struct TextField {
  const char* name;
  std::string ScoreboardRow::*member;
};
constexpr TextField kTextFields[] = {
    {"scenario", &ScoreboardRow::scenario},     {"method", &ScoreboardRow::method},
    {"message", &ScoreboardRow::message},       {"worst_limit", &ScoreboardRow::worst_limit},
    {"worst_unit", &ScoreboardRow::worst_unit},
};

struct CountField {
  const char* name;
  std::optional<long> ScoreboardRow::*member;
};
constexpr CountField kCountFields[] = {
    {"steps", &ScoreboardRow::steps},
    {"rhs_evaluations", &ScoreboardRow::rhs_evaluations},
};

// The number fields of a row: a number or null, but cpu_time_s, a number >= 0 (every run has
// its time).
double number_from(const json& object, const std::string& where, const char* name,
                   Violations& out) {
  const auto it = object.find(name);
  if (it == object.end()) {
    out.push_back({fmt::format("{}.{}", where, name), "missing"});
    return NAN;
  }
  const bool time = std::string_view(name) == "cpu_time_s";
  if (it->is_null() && !time) return NAN;
  if (!it->is_number() || (time && !(it->get<double>() >= 0.0))) {
    out.push_back({fmt::format("{}.{}", where, name),
                   fmt::format("{} expected, not {}", time ? "a number >= 0" : "a number or null",
                               it->is_number() ? fmt::format("{}", it->get<double>())
                                               : json_type_in_words(*it))});
    return NAN;
  }
  return it->get<double>();
}

std::string text_from(const json& object, const std::string& where, const char* name,
                      Violations& out) {
  const auto it = object.find(name);
  if (it == object.end() || !it->is_string()) {
    out.push_back({fmt::format("{}.{}", where, name),
                   it == object.end()
                       ? std::string("missing")
                       : fmt::format("a string expected, not {}", json_type_in_words(*it))});
    return {};
  }
  return it->get<std::string>();
}

std::optional<long> count_from(const json& object, const std::string& where, const char* name,
                               Violations& out) {
  const auto it = object.find(name);
  if (it != object.end() && it->is_null()) return std::nullopt;
  if (it == object.end() || !it->is_number_integer() || it->get<long>() < 0) {
    out.push_back({fmt::format("{}.{}", where, name),
                   it == object.end()
                       ? std::string("missing")
                       : fmt::format("an integer >= 0 or null expected, not {}",
                                     it->is_number() ? it->dump() : json_type_in_words(*it))});
    return std::nullopt;
  }
  return it->get<long>();
}

LimitMargin margin_from(const json& m, const std::string& where, Violations& out) {
  LimitMargin margin;
  if (!m.is_object()) {
    out.push_back({where, fmt::format("an object expected, not {}", json_type_in_words(m))});
    return margin;
  }
  margin.limit = text_from(m, where, "limit", out);
  margin.unit = text_from(m, where, "unit", out);
  margin.bound = number_from(m, where, "bound", out);
  margin.margin = number_from(m, where, "margin", out);
  margin.worst_time_s = number_from(m, where, "worst_time_s", out);
  margin.worst_value = number_from(m, where, "worst_value", out);
  margin.relative_margin = number_from(m, where, "relative_margin", out);
  return margin;
}

// RFC 4180: every text field quoted, a quote doubled.
std::string csv_text(const std::string& text) {
  std::string quoted = "\"";
  for (char c : text) {
    if (c == '"') quoted += '"';
    quoted += (c == '\n' || c == '\r') ? ' ' : c;
  }
  return quoted + "\"";
}

std::string csv_number(double x) {
  return std::isfinite(x) ? fmt::format("{:.17g}", x) : "";
}

const LimitMargin* margin_named(const ScoreboardRow& row, const std::string& limit) {
  for (const LimitMargin& m : row.margins) {
    if (m.limit == limit) return &m;
  }
  return nullptr;
}

bool numbers_agree(double recorded, double rerun, double tolerance) {
  if (std::isnan(recorded) || std::isnan(rerun)) return std::isnan(recorded) == std::isnan(rerun);
  return std::abs(recorded - rerun) <= tolerance * std::max(1.0, std::abs(recorded));
}

// A method of outside code, not in the registry, counts as independent of the BLAS.
bool counts_depend_on_blas(const std::string& method) {
  const ControllerRegistry& registry = ControllerRegistry::instance();
  return registry.contains(method) && registry.find(method).counts_depend_on_blas;
}

std::string count_text(const std::optional<long>& count, const char* unknown) {
  return count ? fmt::format("{}", *count) : std::string(unknown);
}

std::string number_text(double x) {
  return std::isnan(x) ? "null" : fmt::format("{:.17g}", x);
}

// The worst margin as the figure and the table write it: "+1.25 g", "-3.4 deg", "-".
std::string worst_text(const ScoreboardRow& row) {
  if (std::isnan(row.worst_margin)) return "-";
  const std::string unit = row.worst_unit == "1" ? "" : " " + row.worst_unit;
  return fmt::format("{:+.3g}{}", row.worst_margin, unit);
}

std::mutex& folder_mutex() {
  static std::mutex mutex;
  return mutex;
}
std::filesystem::path& folder_slot() {
  static std::filesystem::path folder;
  return folder;
}

}  // namespace

std::vector<std::string> specification_limit_paths() {
  std::vector<std::string> paths = {"max_total_error_m", "settled_error.max_total_error_m"};
  for (const char* range :
       {"angle_of_attack_deg", "normal_load_factor_g", "pitch_deg", "thrust_to_weight",
        "elevator_deg", "elevator_rate_degps", "height_above_ground_m"}) {
    paths.push_back(std::string(range) + ".min");
    paths.push_back(std::string(range) + ".max");
  }
  return paths;
}

json to_json(const ScoreboardRow& row) {
  json j = json::object();
  for (const TextField& f : kTextFields) j[f.name] = row.*f.member;
  j["verdict"] = to_string(row.verdict);
  for (const NumberField& f : kNumberFields) j[f.name] = number_or_null(row.*f.member);
  for (const CountField& f : kCountFields) {
    const std::optional<long>& count = row.*f.member;
    j[f.name] = count ? json(*count) : json(nullptr);
  }
  json margins = json::array();
  for (const LimitMargin& m : row.margins) margins.push_back(to_json(m));
  j["margins"] = std::move(margins);
  return j;
}

ScoreboardRow scoreboard_row_from_json(const json& j, const std::string& where) {
  Violations violations;
  ScoreboardRow row = detail::row_from_json(j, where, violations);
  if (!violations.empty()) {
    throw InputError(fmt::format("{}: {}", violations[0].where, violations[0].what));
  }
  return row;
}

std::vector<std::string> scoreboard_csv_columns() {
  std::vector<std::string> columns = {"scenario", "method",      "verdict",
                                      "message",  "worst_limit", "worst_unit"};
  for (const NumberField& f : kNumberFields) columns.emplace_back(f.name);
  for (const CountField& f : kCountFields) columns.emplace_back(f.name);
  for (const std::string& limit : specification_limit_paths()) {
    columns.push_back("margin." + limit);
    columns.push_back("worst_time_s." + limit);
  }
  return columns;
}

std::string scoreboard_csv(const std::vector<ScoreboardRow>& rows) {
  std::string text = fmt::format("{}\n", fmt::join(scoreboard_csv_columns(), ","));
  for (const ScoreboardRow& row : rows) {
    std::vector<std::string> cells = {csv_text(row.scenario),           csv_text(row.method),
                                      csv_text(to_string(row.verdict)), csv_text(row.message),
                                      csv_text(row.worst_limit),        csv_text(row.worst_unit)};
    for (const NumberField& f : kNumberFields) cells.push_back(csv_number(row.*f.member));
    for (const CountField& f : kCountFields) cells.push_back(count_text(row.*f.member, ""));
    for (const std::string& limit : specification_limit_paths()) {
      const LimitMargin* m = margin_named(row, limit);
      cells.push_back(m ? csv_number(m->margin) : "");
      cells.push_back(m ? csv_number(m->worst_time_s) : "");
    }
    text += fmt::format("{}\n", fmt::join(cells, ","));
  }
  return text;
}

std::string scoreboard_markdown(const std::vector<ScoreboardRow>& rows) {
  // No CPU time: the table is pasted into docs/scoreboard.md, and a time differs every run.
  std::string text =
      "| scenario | method | verdict | worst limit | worst margin | max error (m) | RMS error "
      "(m) | steps | RHS evaluations |\n|---|---|---|---|---:|---:|---:|---:|---:|\n";
  const auto number = [](double x) {
    return std::isnan(x) ? std::string("-") : fmt::format("{:.4g}", x);
  };
  for (const ScoreboardRow& row : rows) {
    const char* const mark = counts_depend_on_blas(row.method) ? "~" : "";
    const auto count = [mark](const std::optional<long>& c) {
      return c ? fmt::format("{}{}", mark, *c) : std::string("-");
    };
    text +=
        fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n", row.scenario, row.method,
                    to_string(row.verdict), row.worst_limit.empty() ? "-" : row.worst_limit,
                    worst_text(row), number(row.max_total_error_m), number(row.rms_total_error_m),
                    count(row.steps), count(row.rhs_evaluations));
  }
  return text;
}

std::string scoreboard_figure_data(const std::vector<ScoreboardRow>& rows) {
  std::vector<std::string> scenarios, methods;
  const auto index_of = [](std::vector<std::string>& names, const std::string& name) {
    const auto at = std::find(names.begin(), names.end(), name);
    if (at != names.end()) return static_cast<std::size_t>(at - names.begin());
    names.push_back(name);
    return names.size() - 1;
  };
  const std::vector<Verdict> verdicts = all_verdicts();
  std::string text =
      "scenario_index,method_index,verdict_index,verdict,worst_limit,worst_margin,scenario,"
      "method\n";
  for (const ScoreboardRow& row : rows) {
    const std::size_t verdict = static_cast<std::size_t>(
        std::find(verdicts.begin(), verdicts.end(), row.verdict) - verdicts.begin());
    text += fmt::format("{},{},{},{},{},{},{},{}\n", index_of(scenarios, row.scenario),
                        index_of(methods, row.method), verdict, csv_text(to_string(row.verdict)),
                        csv_text(row.worst_limit.empty() ? " " : row.worst_limit),
                        csv_text(worst_text(row)), csv_text(row.scenario), csv_text(row.method));
  }
  return text;
}

std::vector<ScoreboardDifference> scoreboard_row_differences(const ScoreboardRow& recorded,
                                                             const ScoreboardRow& rerun,
                                                             double tolerance) {
  std::vector<ScoreboardDifference> out;
  const auto differ = [&](const std::string& field, std::string was, std::string now) {
    out.push_back({recorded.scenario, recorded.method, field, std::move(was), std::move(now)});
  };
  for (const TextField& f : kTextFields) {
    if (recorded.*f.member != rerun.*f.member) differ(f.name, recorded.*f.member, rerun.*f.member);
  }
  if (recorded.verdict != rerun.verdict) {
    differ("verdict", to_string(recorded.verdict), to_string(rerun.verdict));
  }
  for (const NumberField& f : kNumberFields) {
    if (f.member == &ScoreboardRow::cpu_time_s) continue;
    if (!numbers_agree(recorded.*f.member, rerun.*f.member, tolerance)) {
      differ(f.name, number_text(recorded.*f.member), number_text(rerun.*f.member));
    }
  }
  for (const CountField& f : kCountFields) {
    if (recorded.*f.member != rerun.*f.member) {
      differ(f.name, count_text(recorded.*f.member, "null"), count_text(rerun.*f.member, "null"));
    }
  }
  for (const std::string& limit : specification_limit_paths()) {
    const LimitMargin* was = margin_named(recorded, limit);
    const LimitMargin* now = margin_named(rerun, limit);
    if (!was && !now) continue;
    if (!was || !now) {
      differ("margins." + limit, was ? "set" : "absent", now ? "set" : "absent");
      continue;
    }
    const std::pair<const char*, double LimitMargin::*> fields[] = {
        {"bound", &LimitMargin::bound},
        {"margin", &LimitMargin::margin},
        {"worst_time_s", &LimitMargin::worst_time_s},
        {"worst_value", &LimitMargin::worst_value},
        {"relative_margin", &LimitMargin::relative_margin}};
    for (const auto& [name, member] : fields) {
      if (!numbers_agree(was->*member, now->*member, tolerance)) {
        differ(fmt::format("margins.{}.{}", limit, name), number_text(was->*member),
               number_text(now->*member));
      }
    }
  }
  return out;
}

namespace detail {

ScoreboardRow row_from_json(const json& j, const std::string& where,
                            std::vector<ScoreboardViolation>& out) {
  ScoreboardRow row;
  if (!j.is_object()) {
    out.push_back({where, fmt::format("an object expected, not {}", json_type_in_words(j))});
    return row;
  }
  for (const TextField& f : kTextFields) row.*f.member = text_from(j, where, f.name, out);
  const std::size_t before = out.size();
  const std::string verdict = text_from(j, where, "verdict", out);
  try {
    if (out.size() == before) row.verdict = verdict_from_string(verdict);
  } catch (const InputError& e) {
    out.push_back({where + ".verdict", e.what()});
  }
  for (const NumberField& f : kNumberFields) row.*f.member = number_from(j, where, f.name, out);
  for (const CountField& f : kCountFields) row.*f.member = count_from(j, where, f.name, out);
  const auto margins = j.find("margins");
  if (margins == j.end() || !margins->is_array()) {
    out.push_back({where + ".margins",
                   margins == j.end()
                       ? std::string("missing")
                       : fmt::format("an array expected, not {}", json_type_in_words(*margins))});
    return row;
  }
  for (std::size_t i = 0; i < margins->size(); ++i) {
    row.margins.push_back(margin_from((*margins)[i], fmt::format("{}.margins[{}]", where, i), out));
  }
  return row;
}

std::vector<std::string> row_field_names() {
  std::vector<std::string> names;
  for (const TextField& f : kTextFields) names.emplace_back(f.name);
  names.emplace_back("verdict");
  for (const NumberField& f : kNumberFields) names.emplace_back(f.name);
  for (const CountField& f : kCountFields) names.emplace_back(f.name);
  names.emplace_back("margins");
  return names;
}

std::vector<std::string> margin_field_names() {
  return {"limit", "unit", "bound", "margin", "worst_time_s", "worst_value", "relative_margin"};
}

bool set_default_scenario_folder(const char* folder) {
  const std::lock_guard lock(folder_mutex());
  folder_slot() = folder;
  return true;
}

std::filesystem::path default_scenario_folder() {
  const std::lock_guard lock(folder_mutex());
  return folder_slot().empty() ? std::filesystem::path("scenarios") : folder_slot();
}

}  // namespace detail
}  // namespace ctol
