// Private to the scoreboard (not installed): one scenario prepared for its cells, and one cell
// flown and judged. What the board, its sweep study and run_scenario share.
#pragma once

#include <exception>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/analysis/specification.hpp"
#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/scoreboard/scoreboard.hpp"

namespace ctol::detail {

// What every run of one scenario shares.
struct PreparedScenario {
  std::shared_ptr<const Scenario> scenario;
  Specification spec;
  ScenarioFeedforward feedforward;  // computed by compute_feedforward
};

// Reads the file and its specification (InputError for either), and a specification that the
// scenario's run could not be judged by.
PreparedScenario prepared_from(Scenario scenario);
PreparedScenario read_prepared(const std::filesystem::path& file);

// The stable inversion along the command, shared by the methods that feed it forward and by an
// exact start. Its failure is not the scenario's: it is the row of each method that needs it.
void compute_feedforward(PreparedScenario& p);

// One cell: the run flown and judged (fly, flight.hpp), and the row's figures of the flight.
// Whatever throws ends up in the row. The samples flown go to `kept` when given.
ScoreboardRow run_cell(const PreparedScenario& p, const RunController& controller,
                       std::optional<SimulationResult>* kept = nullptr);
// The same with the registered `method` and no parameters.
ScoreboardRow run_cell(const PreparedScenario& p, const std::string& method);

// The registered controllers requested, in the registry's order (all when none is requested);
// InputError for an unknown name.
std::vector<std::string> chosen_methods(const std::vector<std::string>& requested);
// The scenario files of `folder` requested by name (all when none is); InputError for an
// unknown name.
std::vector<std::filesystem::path> chosen_files(const std::filesystem::path& folder,
                                                const std::vector<std::string>& requested);

// A row of the schema read from JSON as far as it goes: each field missing or of another type is
// one violation in `out` (its JSON path under `where`), and the rest is read on. Fields the
// schema does not have are not looked at.
ScoreboardRow row_from_json(const nlohmann::json& j, const std::string& where,
                            std::vector<ScoreboardViolation>& out);
// The fields of a row and of one of its margins, in the schema's order.
std::vector<std::string> row_field_names();
std::vector<std::string> margin_field_names();

}  // namespace ctol::detail
