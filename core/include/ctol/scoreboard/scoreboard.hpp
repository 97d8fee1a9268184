// The scoreboard: every scenario file of a folder flown by every registered controller, each run
// judged by its scenario's specification, in one fixed, versioned schema (docs/scoreboard.md).
// A run that throws or diverges gets its class and message in its row; the board goes on.
//
// A controller of an outside project enters the board with one statement in its own source,
// as every built-in one does (controller_registry.hpp),
//
//   CTOL_REGISTER(ctol::ControllerRegistry, {.name = "my_lqr", .summary = "...",
//                                            .make = make_my_lqr});
//
// where make_my_lqr(const DesignContext&, const nlohmann::json& parameters) returns a
// std::unique_ptr<Controller>, and by linking ctol::scoreboard_main, whose main() is the
// suite's `scoreboard` program (docs/extending.md, An outside controller).
#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/analysis/specification.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/scenario/run.hpp"

namespace ctol {

inline constexpr int kScoreboardSchemaVersion = 1;

struct Scenario;  // scenario.hpp

// One scenario flown by one method: what the schema's row holds (docs/scoreboard.md, field by
// field). NaN where a quantity is not known (a run that never started); null in JSON, empty in
// the CSV.
struct ScoreboardRow {
  static constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
  std::string scenario;  // the scenario file's name without ".json"
  std::string method;    // the registered controller
  Verdict verdict = Verdict::pass;
  std::string message;  // empty on pass
  double failed_at_s = kUnknown;
  std::vector<LimitMargin> margins;  // one per bound of the scenario's specification
  std::string worst_limit;           // the limit with the smallest relative margin ("" if none)
  double worst_margin = kUnknown;    // its margin, in its unit
  std::string worst_unit;
  double worst_relative_margin = kUnknown;
  double simulated_s = kUnknown;  // the time the run reached
  double max_total_error_m = kUnknown;
  double rms_total_error_m = kUnknown;
  double peak_thrust_to_weight = kUnknown;
  double min_thrust_to_weight = kUnknown;
  double peak_elevator_deg = kUnknown;  // max |elevator|, NaN when the plant does not know it
  double peak_elevator_rate_degps = kUnknown;
  double min_angle_of_attack_deg = kUnknown;
  double max_angle_of_attack_deg = kUnknown;
  double min_load_factor_g = kUnknown;
  double max_load_factor_g = kUnknown;
  double cpu_time_s = kUnknown;  // design and run, this thread's CPU time
  // The integrator's accepted steps and right-hand-side evaluations: of a run that finished (an
  // integration that stopped early does not report them).
  std::optional<long> steps;
  std::optional<long> rhs_evaluations;
};

// The fields of a row as a results.json row (every field, NaN as null) and back: the reader is
// strict (a missing field or a wrong type throws InputError naming the row and the field).
nlohmann::json to_json(const ScoreboardRow& row);
ScoreboardRow scoreboard_row_from_json(const nlohmann::json& row, const std::string& where);

// The names of the CSV columns, in order: the fixed fields, then a margin and a worst time for
// every limit a specification can set (empty where the scenario does not set it).
std::vector<std::string> scoreboard_csv_columns();
std::string scoreboard_csv(const std::vector<ScoreboardRow>& rows);
// A Markdown table: scenario, method, verdict, worst limit and margin, max and RMS error, steps
// and right-hand-side evaluations.
std::string scoreboard_markdown(const std::vector<ScoreboardRow>& rows);
// The figure's cells, one CSV line each: scenario index, method index, verdict index (the order
// of all_verdicts()), the verdict, the worst limit, its margin as text, the scenario and the
// method.
std::string scoreboard_figure_data(const std::vector<ScoreboardRow>& rows);

// Every limit path a specification can set ("max_total_error_m", "angle_of_attack_deg.min", ...),
// in the order the CSV has them.
std::vector<std::string> specification_limit_paths();

// Why `name` cannot name a scenario, or "" when it can: a scenario name is 1 to 200 letters,
// digits, '_', '-' and '.', the first not '-' or '.' (no path separator, space, control
// character, '|' or ',', so that it stays one cell of every table and one item of --scenarios).
std::string scenario_name_problem(std::string_view name);

// The scenario files of `folder` (*.json directly in it, a symbolic link followed), sorted by
// name. InputError when the folder does not exist, is not a folder or has none, or for an entry
// *.json that is not a regular file (a FIFO, a folder, a link that resolves to none) or whose
// name is no scenario name.
std::vector<std::filesystem::path> scenario_files(const std::filesystem::path& folder);

struct ScoreboardOptions {
  std::filesystem::path scenario_folder;
  std::vector<std::string> scenarios;  // names to run (empty: every file of the folder)
  std::vector<std::string> methods;    // registered controllers (empty: every one)
  unsigned threads = 0;                // of the sweep engine; 0: the machine's cores
  // Called after each finished row with the number done and the total (from one thread at a
  // time).
  std::function<void(std::size_t done, std::size_t total, const ScoreboardRow& row)> progress;
};

struct Scoreboard {
  std::filesystem::path scenario_folder;
  std::vector<std::string> scenarios;  // as run, sorted
  // Per scenario: the CPU time of its stable inversion, shared by its rows (not in their time).
  std::vector<double> inversion_cpu_time_s;
  std::vector<std::string> methods;  // in the registry's order
  std::vector<ScoreboardRow> rows;   // scenario-major, then by method
  double wall_time_s = 0.0;
};

// Reads every scenario (a bad file, an unknown scenario or method name: InputError before any
// run), then runs every scenario x method as a ScoreboardStudy on the sweep engine's threads
// (scoreboard_study.hpp). Never throws for a run: its row holds what happened.
Scoreboard run_scoreboard(const ScoreboardOptions& options);
// results.json: {"schema", "schema_version", "scenario_folder", "scenarios", "methods",
// "inversion_cpu_time_s", "rows"}.
nlohmann::json to_json(const Scoreboard& board);

// One scenario file flown by one registered method: its row (never throws for the run).
ScoreboardRow run_scoreboard_cell(const std::filesystem::path& scenario_file,
                                  const std::string& method);

// ---- one scenario flown once, with its trajectory (what the Python module's run() calls) ------

// A cell of the scoreboard with the samples it flew.
struct ScenarioRun {
  ScoreboardRow row;
  // The run's samples (up to its failure for one that stopped early); none when it never
  // started (the design or the inversion failed, or the controller threw).
  std::optional<SimulationResult> result;
  double inversion_cpu_time_s = 0.0;  // the stable inversion along the command (not in the row)
};

// `scenario` flown as a scoreboard cell flies it (its specification read and checked, the stable
// inversion along its command computed, then design, start, run, judge) by the registered
// `method` with `parameters` (checked first: ParameterError naming "parameters.KEY"). Throws
// InputError for a specification that cannot judge the scenario or an unknown method; never for
// the run: the row holds what happened.
ScenarioRun run_scenario(const Scenario& scenario, const std::string& method,
                         const nlohmann::json& parameters);
// The same with `controller` (a registered one, or a factory of outside code and its row's name).
ScenarioRun run_scenario(const Scenario& scenario, const RunController& controller);

// A field of a row that a re-run gave differently.
struct ScoreboardDifference {
  std::string scenario, method, field;
  std::string recorded, rerun;
};
// Every field of `rerun` that differs from `recorded`, but the CPU time (which no two runs
// share): numbers within a relative `tolerance` (of max(1, |recorded|)) count as equal, NaN
// equals NaN, text must be equal.
std::vector<ScoreboardDifference> scoreboard_row_differences(const ScoreboardRow& recorded,
                                                             const ScoreboardRow& rerun,
                                                             double tolerance);

// A rule of schema version 1 that a results document breaks: where (its JSON path, e.g.
// "rows[3].margins[1].unit", or "rows" for the document's list) and what.
struct ScoreboardViolation {
  std::string where;
  std::string what;
};

// A results document that breaks its schema: every violation, in the document's order. Its
// what() is the first, and how many more there are.
class ScoreboardSchemaError : public InputError {
 public:
  explicit ScoreboardSchemaError(std::vector<ScoreboardViolation> violations);
  const std::vector<ScoreboardViolation>& violations() const { return violations_; }

 private:
  std::vector<ScoreboardViolation> violations_;
};

// Every rule of schema version 1 that `results` breaks (docs/scoreboard.md, Re-checking a
// results file): the top-level fields and the rows' fields each present once with its type and
// nothing else, the scenarios sorted scenario names, the methods registered ones in the
// registry's order, one inversion time per scenario, the rows exactly scenarios x methods in the
// board's order, and each row's margins the bounds its scenario's specification sets (its
// scenario read from `scenario_folder`, or the folder the document names when empty), in their
// order and units. Reads the scenario files only when the rest holds; InputError for a scenario
// folder or file that cannot be read.
std::vector<ScoreboardViolation> scoreboard_violations(
    const nlohmann::json& results, const std::filesystem::path& scenario_folder = {});

// Re-runs every row of a results.json document (its scenarios from `scenario_folder`, or from
// the folder the document names when empty) and returns the differences. ScoreboardSchemaError
// for a document that breaks its schema (scoreboard_violations), found before any re-run.
// The re-runs go on `threads` threads of the sweep engine (0: the machine's cores), with its
// progress line on stderr when `progress_line` and stderr is a terminal.
std::vector<ScoreboardDifference> verify_scoreboard(
    const nlohmann::json& results, const std::filesystem::path& scenario_folder = {},
    double tolerance = 1e-9, unsigned threads = 0, bool progress_line = false);

// The scoreboard program (the main() of ctol::scoreboard_main): --help shows its options.
// `default_scenario_folder` is where it looks for scenarios without --scenario-folder.
int scoreboard_main(int argc, char** argv, const std::filesystem::path& default_scenario_folder);

namespace detail {
// The folder an including program was built to find the scenarios in (set by the header below
// when CTOL_SCENARIO_FOLDER is defined: ctol::scoreboard_main defines it for whoever links it).
bool set_default_scenario_folder(const char* folder);
std::filesystem::path default_scenario_folder();
}  // namespace detail

}  // namespace ctol

#ifdef CTOL_SCENARIO_FOLDER
namespace ctol::detail {
[[maybe_unused]] inline const bool scenario_folder_is_set =
    set_default_scenario_folder(CTOL_SCENARIO_FOLDER);
}
#endif
