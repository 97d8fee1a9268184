// --verify: a results document checked against schema version 1 as a whole (every violation,
// before any run), then each of its rows re-run from its scenario and method and compared field
// by field (docs/scoreboard.md, Re-checking a results file).
#include <algorithm>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/analysis/specification.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/scoreboard/scoreboard.hpp"
#include "ctol/scoreboard/scoreboard_study.hpp"
#include "ctol/sweep/sweep.hpp"
#include "scoreboard_cell.hpp"

namespace ctol {
namespace {

using nlohmann::json;
using Violations = std::vector<ScoreboardViolation>;
using Names = std::vector<std::string>;

constexpr const char* kNotOfTheSchema = "not a field of schema version 1";

// The scenarios and methods of a document that lists them right: its rows' order.
struct Grid {
  Names scenarios, methods;
};

std::string missing_or_not(const json& object, const char* key, const char* expected) {
  const auto it = object.find(key);
  return it == object.end() ? std::string("missing")
                            : fmt::format("{} expected, not {}", expected, json_type_in_words(*it));
}

void check_no_other_fields(const json& object, const Names& fields, const std::string& where,
                           Violations& out) {
  for (const auto& item : object.items()) {
    if (std::find(fields.begin(), fields.end(), item.key()) == fields.end()) {
      out.push_back({where.empty() ? item.key() : where + "." + item.key(), kNotOfTheSchema});
    }
  }
}

// schema and schema_version: false when the document is no board of this version (nothing
// else is checked then).
bool check_version(const json& d, Violations& out) {
  const auto schema = d.find("schema");
  if (schema == d.end() || *schema != "ctol-scoreboard") {
    out.push_back(
        {"schema", schema == d.end()
                       ? std::string("missing")
                       : fmt::format("{} where \"ctol-scoreboard\" expected", schema->dump())});
  }
  const auto version = d.find("schema_version");
  if (version == d.end() || !version->is_number_integer()) {
    out.push_back({"schema_version", missing_or_not(d, "schema_version", "an integer")});
  } else if (*version != kScoreboardSchemaVersion) {
    out.push_back({"schema_version", fmt::format("{}: this program reads version {}",
                                                 version->dump(), kScoreboardSchemaVersion)});
  }
  return out.empty();
}

void check_top_fields(const json& d, Violations& out) {
  const auto folder = d.find("scenario_folder");
  if (folder == d.end() || !folder->is_string() || folder->get<std::string>().empty()) {
    out.push_back({"scenario_folder", missing_or_not(d, "scenario_folder", "a folder's path")});
  }
  if (d.contains(kProvenanceKey) && !d.at(kProvenanceKey).is_object()) {
    out.push_back({kProvenanceKey, missing_or_not(d, kProvenanceKey, "an object")});
  }
  check_no_other_fields(d,
                        {"schema", "schema_version", "scenario_folder", "scenarios", "methods",
                         "inversion_cpu_time_s", "rows", kProvenanceKey},
                        "", out);
}

// A non-empty array of strings at `key`; nullopt (and its violations) when it is not one.
std::optional<Names> names_at(const json& d, const char* key, Violations& out) {
  const auto it = d.find(key);
  if (it == d.end() || !it->is_array() || it->empty()) {
    out.push_back({key, it != d.end() && it->is_array()
                            ? std::string("empty: a board has one or more")
                            : missing_or_not(d, key, "an array")});
    return std::nullopt;
  }
  Names names;
  for (std::size_t i = 0; i < it->size(); ++i) {
    if (!(*it)[i].is_string()) {
      out.push_back({fmt::format("{}[{}]", key, i),
                     fmt::format("a string expected, not {}", json_type_in_words((*it)[i]))});
    } else {
      names.push_back((*it)[i].get<std::string>());
    }
  }
  if (names.size() != it->size()) return std::nullopt;
  return names;
}

// The scenarios: scenario names, sorted, each once.
std::optional<Names> scenarios_of(const json& d, Violations& out) {
  std::optional<Names> names = names_at(d, "scenarios", out);
  if (!names) return names;
  const std::size_t before = out.size();
  for (std::size_t i = 0; i < names->size(); ++i) {
    const std::string& name = (*names)[i];
    const std::string where = fmt::format("scenarios[{}]", i);
    if (const std::string problem = scenario_name_problem(name); !problem.empty()) {
      out.push_back({where, problem});
    } else if (i > 0 && !((*names)[i - 1] < name)) {
      out.push_back({where, fmt::format("'{}' after '{}': the scenarios are sorted by name, each "
                                        "once",
                                        name, (*names)[i - 1])});
    }
  }
  if (out.size() != before) return std::nullopt;
  return names;
}

// The methods: registered controllers in the registry's order, each once.
std::optional<Names> methods_of(const json& d, Violations& out) {
  std::optional<Names> names = names_at(d, "methods", out);
  if (!names) return names;
  const Names registered = ControllerRegistry::instance().names();
  const std::size_t before = out.size();
  std::size_t last = 0;  // 1 + the registry's index of the latest method so far
  for (std::size_t i = 0; i < names->size(); ++i) {
    const std::string where = fmt::format("methods[{}]", i);
    const auto at = std::find(registered.begin(), registered.end(), (*names)[i]);
    if (at == registered.end()) {
      out.push_back({where, fmt::format("unknown method '{}' (known: {})", (*names)[i],
                                        detail::join_names(registered))});
      continue;
    }
    const auto index = static_cast<std::size_t>(at - registered.begin()) + 1;
    if (index <= last) {
      out.push_back({where, fmt::format("'{}' after '{}': the methods are in the registry's "
                                        "order, each once",
                                        (*names)[i], (*names)[i - 1])});
    }
    last = std::max(last, index);
  }
  if (out.size() != before) return std::nullopt;
  return names;
}

void check_inversion_times(const json& d, const std::optional<Names>& scenarios, Violations& out) {
  const char* key = "inversion_cpu_time_s";
  const auto it = d.find(key);
  if (it == d.end() || !it->is_array()) {
    out.push_back({key, missing_or_not(d, key, "an array")});
    return;
  }
  if (scenarios && it->size() != scenarios->size()) {
    out.push_back({key, fmt::format("{} entries for {} scenarios (one each)", it->size(),
                                    scenarios->size())});
  }
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& t = (*it)[i];
    if (!t.is_number() || !(t.get<double>() >= 0.0)) {
      out.push_back({fmt::format("{}[{}]", key, i),
                     fmt::format("a number >= 0 expected, not {}",
                                 t.is_number() ? t.dump() : json_type_in_words(t))});
    }
  }
}

// Row i is cell (i / methods, i % methods) of the grid.
void check_cell(const json& j, std::size_t i, const Grid& grid, const std::string& where,
                Violations& out) {
  const std::size_t m = grid.methods.size();
  const std::pair<const char*, const std::string&> fields[] = {{"scenario", grid.scenarios[i / m]},
                                                               {"method", grid.methods[i % m]}};
  for (const auto& [field, expected] : fields) {
    const auto it = j.find(field);
    if (it == j.end() || !it->is_string() || *it == expected) continue;
    out.push_back({fmt::format("{}.{}", where, field),
                   fmt::format("'{}' where the board's order (scenario by scenario, {} methods "
                               "each) has '{}'",
                               it->get<std::string>(), m, expected)});
  }
}

// The rows: each of the schema and nothing more, and exactly scenarios x methods in this order.
std::vector<ScoreboardRow> rows_of(const json& d, const std::optional<Grid>& grid,
                                   Violations& out) {
  const auto it = d.find("rows");
  if (it == d.end() || !it->is_array()) {
    out.push_back({"rows", missing_or_not(d, "rows", "an array")});
    return {};
  }
  const std::size_t cells = grid ? grid->scenarios.size() * grid->methods.size() : 0;
  if (grid && it->size() != cells) {
    out.push_back(
        {"rows", fmt::format("{} rows where {} scenarios x {} methods make {}", it->size(),
                             grid->scenarios.size(), grid->methods.size(), cells)});
  }
  const Names fields = detail::row_field_names(), margin_fields = detail::margin_field_names();
  std::vector<ScoreboardRow> rows;
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& j = (*it)[i];
    const std::string where = fmt::format("rows[{}]", i);
    rows.push_back(detail::row_from_json(j, where, out));
    if (!j.is_object()) continue;
    check_no_other_fields(j, fields, where, out);
    const auto margins = j.find("margins");
    for (std::size_t k = 0; margins != j.end() && margins->is_array() && k < margins->size(); ++k) {
      if (!(*margins)[k].is_object()) continue;
      check_no_other_fields((*margins)[k], margin_fields, fmt::format("{}.margins[{}]", where, k),
                            out);
    }
    if (grid && i < cells) check_cell(j, i, *grid, where, out);
  }
  return rows;
}

// The margins of `row` are the bounds its scenario's specification sets, in their order and
// units; a run that never started (a failure class) may have none.
void check_margins(const ScoreboardRow& row, const std::vector<LimitMargin>& bounds,
                   const std::string& where, Violations& out) {
  if (row.margins.empty() && is_failure_class(row.verdict)) return;
  if (row.margins.size() != bounds.size()) {
    out.push_back({where + ".margins",
                   fmt::format("{} entries where the specification of '{}' sets {} bounds",
                               row.margins.size(), row.scenario, bounds.size())});
  }
  for (std::size_t k = 0; k < std::min(row.margins.size(), bounds.size()); ++k) {
    const LimitMargin& m = row.margins[k];
    if (m.limit != bounds[k].limit) {
      out.push_back(
          {fmt::format("{}.margins[{}].limit", where, k),
           fmt::format("'{}' where the specification sets '{}'", m.limit, bounds[k].limit)});
    } else if (m.unit != bounds[k].unit) {
      out.push_back({fmt::format("{}.margins[{}].unit", where, k),
                     fmt::format("'{}' where {} is in '{}'", m.unit, m.limit, bounds[k].unit)});
    }
  }
}

// The bounds `p`'s specification sets, in their order: the margins of a run without a sample.
std::optional<std::vector<LimitMargin>> bounds_of(const detail::PreparedScenario& p) {
  try {
    return evaluate(p.spec, SimulationResult{}, flown_plant(*p.scenario), *p.scenario->command)
        .margins;
  } catch (const InputError&) {  // a specification this plant cannot be judged by: every run
    return std::nullopt;         // says so in its row, which the re-run compares
  }
}

// Each scenario read from the folder's own files, and the margins of its rows checked.
void check_against_scenarios(const std::filesystem::path& folder, const Grid& grid,
                             const std::vector<ScoreboardRow>& rows, Violations& out) {
  const std::vector<std::filesystem::path> files = scenario_files(folder);
  const std::size_t m = grid.methods.size();
  for (std::size_t s = 0; s < grid.scenarios.size(); ++s) {
    const std::string& name = grid.scenarios[s];
    const auto file = std::find_if(files.begin(), files.end(), [&](const std::filesystem::path& f) {
      return f.stem() == name;
    });
    if (file == files.end()) {
      out.push_back({fmt::format("scenarios[{}]", s),
                     fmt::format("no scenario file '{}.json' in '{}'", name, folder.string())});
      continue;
    }
    const std::optional<std::vector<LimitMargin>> bounds = bounds_of(detail::read_prepared(*file));
    for (std::size_t i = s * m; bounds && i < (s + 1) * m; ++i) {
      check_margins(rows[i], *bounds, fmt::format("rows[{}]", i), out);
    }
  }
}

std::filesystem::path folder_of(const json& results, const std::filesystem::path& given) {
  return given.empty() ? std::filesystem::path(results.at("scenario_folder").get<std::string>())
                       : given;
}

std::string first_and_count(const std::vector<ScoreboardViolation>& violations) {
  if (violations.empty()) return "the document breaks schema version 1";
  const std::string more =
      violations.size() > 1 ? fmt::format(" (and {} more violations)", violations.size() - 1) : "";
  return fmt::format("{}: {}{}", violations[0].where, violations[0].what, more);
}

}  // namespace

ScoreboardSchemaError::ScoreboardSchemaError(std::vector<ScoreboardViolation> violations)
    : InputError(first_and_count(violations)), violations_(std::move(violations)) {}

std::vector<ScoreboardViolation> scoreboard_violations(
    const json& results, const std::filesystem::path& scenario_folder) {
  Violations out;
  if (!results.is_object()) {
    out.push_back(
        {"the document", fmt::format("an object expected, not {}", json_type_in_words(results))});
    return out;
  }
  if (!check_version(results, out)) return out;
  check_top_fields(results, out);
  const std::optional<Names> scenarios = scenarios_of(results, out);
  const std::optional<Names> methods = methods_of(results, out);
  check_inversion_times(results, scenarios, out);
  std::optional<Grid> grid;
  if (scenarios && methods) grid = Grid{*scenarios, *methods};
  const std::vector<ScoreboardRow> rows = rows_of(results, grid, out);
  if (out.empty()) check_against_scenarios(folder_of(results, scenario_folder), *grid, rows, out);
  return out;
}

std::vector<ScoreboardDifference> verify_scoreboard(const json& results,
                                                    const std::filesystem::path& scenario_folder,
                                                    double tolerance, unsigned threads,
                                                    bool progress_line) {
  Violations violations = scoreboard_violations(results, scenario_folder);
  if (!violations.empty()) throw ScoreboardSchemaError(std::move(violations));
  const Names scenarios = results.at("scenarios").get<Names>();
  const Names methods = results.at("methods").get<Names>();
  const json& rows = results.at("rows");
  std::vector<ScoreboardRow> recorded;
  std::vector<ScoreboardCell> cells;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    recorded.push_back(scoreboard_row_from_json(rows[i], fmt::format("rows[{}]", i)));
    cells.push_back({i / methods.size(), i % methods.size()});
  }
  const ScoreboardStudy study(folder_of(results, scenario_folder), scenarios, methods, cells);
  SweepOptions sweep;
  sweep.threads = threads;
  sweep.progress = progress_line;
  const std::vector<ScoreboardRow> reruns = study.board(run_sweep(study, sweep).rows).rows;
  std::vector<ScoreboardDifference> differences;
  for (std::size_t i = 0; i < recorded.size(); ++i) {
    for (ScoreboardDifference& d : scoreboard_row_differences(recorded[i], reruns[i], tolerance)) {
      differences.push_back(std::move(d));
    }
  }
  return differences;
}

}  // namespace ctol
