// The scoreboard's sweep study: its cells, the rows of the schema with their case index, and the
// board's files made from rows alone (so that shards merged write what one run writes).
#include "ctol/scoreboard/scoreboard_study.hpp"

#include <cmath>
#include <cstdint>
#include <map>
#include <mutex>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "scoreboard_cell.hpp"

namespace ctol {
namespace {

using nlohmann::json;

// FNV-1a 64 of a scenario file's bytes: shards or a restart of other scenario files are found.
std::string file_fingerprint(const std::filesystem::path& file) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const unsigned char c : read_regular_file(file, kMaxJsonFileBytes, "scenario file")) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", hash);
}

std::vector<ScoreboardCell> every_cell(std::size_t scenarios, std::size_t methods) {
  std::vector<ScoreboardCell> cells;
  for (std::size_t s = 0; s < scenarios; ++s) {
    for (std::size_t m = 0; m < methods; ++m) cells.push_back({s, m});
  }
  return cells;
}

bool is_every_cell(const std::vector<ScoreboardCell>& cells, std::size_t methods) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (cells[i].scenario != i / methods || cells[i].method != i % methods) return false;
  }
  return true;
}

std::vector<std::string> names_at(const json& settings, const char* key) {
  const auto it = settings.find(key);
  if (it == settings.end() || !it->is_array()) {
    throw InputError(fmt::format("scoreboard settings.{}: an array of strings expected", key));
  }
  std::vector<std::string> names;
  for (const json& name : *it) {
    if (!name.is_string()) {
      throw InputError(fmt::format("scoreboard settings.{}: an array of strings expected", key));
    }
    names.push_back(name.get<std::string>());
  }
  return names;
}

std::vector<ScoreboardCell> cells_at(const json& settings, std::size_t scenarios,
                                     std::size_t methods) {
  if (!settings.contains("cells")) return every_cell(scenarios, methods);
  std::vector<ScoreboardCell> cells;
  for (const json& pair : settings.at("cells")) {
    if (!pair.is_array() || pair.size() != 2 || !pair[0].is_number_unsigned() ||
        !pair[1].is_number_unsigned() || pair[0].get<std::size_t>() >= scenarios ||
        pair[1].get<std::size_t>() >= methods) {
      throw InputError("scoreboard settings.cells: [scenario, method] index pairs expected");
    }
    cells.push_back({pair[0].get<std::size_t>(), pair[1].get<std::size_t>()});
  }
  return cells;
}

}  // namespace

struct ScoreboardStudy::SharedScenario {
  detail::PreparedScenario prepared;
  std::once_flag inversion;
};

struct ScoreboardStudy::Progress {
  std::function<void(std::size_t done, std::size_t total, const ScoreboardRow& row)> report;
  std::mutex mutex;
  std::size_t done = 0;
};

ScoreboardStudy::ScoreboardStudy() : progress_(std::make_unique<Progress>()) {}

ScoreboardStudy::ScoreboardStudy(const ScoreboardOptions& options) : ScoreboardStudy() {
  folder_ = std::filesystem::absolute(options.scenario_folder).lexically_normal();
  methods_ = detail::chosen_methods(options.methods);
  read_scenarios(detail::chosen_files(options.scenario_folder, options.scenarios));
  cells_ = every_cell(scenarios_.size(), methods_.size());
  progress_->report = options.progress;
}

ScoreboardStudy::ScoreboardStudy(const std::filesystem::path& folder,
                                 std::vector<std::string> scenarios,
                                 std::vector<std::string> methods,
                                 std::vector<ScoreboardCell> cells)
    : ScoreboardStudy() {
  folder_ = std::filesystem::absolute(folder).lexically_normal();
  for (const std::string& method : methods) ControllerRegistry::instance().find(method);
  methods_ = std::move(methods);
  // Only files of the folder's own listing: a name is never a path.
  std::vector<std::filesystem::path> files;
  for (const std::string& name : scenarios) {
    files.push_back(detail::chosen_files(folder, {name}).at(0));
  }
  read_scenarios(files);
  for (const ScoreboardCell& cell : cells) {
    if (cell.scenario >= scenarios_.size() || cell.method >= methods_.size()) {
      throw InputError(
          fmt::format("scoreboard: cell [{}, {}] is past the {} scenarios or {} methods",
                      cell.scenario, cell.method, scenarios_.size(), methods_.size()));
    }
  }
  cells_ = std::move(cells);
}

ScoreboardStudy::~ScoreboardStudy() = default;

void ScoreboardStudy::read_scenarios(const std::vector<std::filesystem::path>& files) {
  for (const std::filesystem::path& file : files) {
    auto shared = std::make_unique<SharedScenario>();
    shared->prepared = detail::read_prepared(file);
    scenarios_.push_back(shared->prepared.scenario->name);
    fingerprints_.push_back(file_fingerprint(file));
    shared_.push_back(std::move(shared));
  }
}

std::unique_ptr<ScoreboardStudy> ScoreboardStudy::from_settings(const json& settings) {
  if (!settings.is_object() || !settings.contains("scenario_folder") ||
      !settings.at("scenario_folder").is_string()) {
    throw InputError("scoreboard settings.scenario_folder: a string expected");
  }
  std::unique_ptr<ScoreboardStudy> study(new ScoreboardStudy());
  study->folder_ = settings.at("scenario_folder").get<std::string>();
  study->scenarios_ = names_at(settings, "scenarios");
  study->methods_ = names_at(settings, "methods");
  study->fingerprints_ = names_at(settings, "scenario_fingerprints");
  if (study->fingerprints_.size() != study->scenarios_.size()) {
    throw InputError("scoreboard settings.scenario_fingerprints: one per scenario expected");
  }
  study->cells_ = cells_at(settings, study->scenarios_.size(), study->methods_.size());
  return study;
}

json ScoreboardStudy::settings() const {
  json s = {{"scenario_folder", folder_.string()},
            {"scenarios", scenarios_},
            {"methods", methods_},
            {"scenario_fingerprints", fingerprints_}};
  if (!is_every_cell(cells_, methods_.size()) ||
      cells_.size() != scenarios_.size() * methods_.size()) {
    json cells = json::array();
    for (const ScoreboardCell& cell : cells_) cells.push_back({cell.scenario, cell.method});
    s["cells"] = std::move(cells);
  }
  return s;
}

json ScoreboardStudy::compute_row(std::size_t index) const {
  if (shared_.empty()) {
    throw Error("scoreboard: a study made from recorded settings makes files, it runs no case");
  }
  const ScoreboardCell cell = cells_.at(index);
  SharedScenario& shared = *shared_[cell.scenario];
  std::call_once(shared.inversion, [&] { detail::compute_feedforward(shared.prepared); });
  const ScoreboardRow row = detail::run_cell(shared.prepared, methods_[cell.method]);
  json j = to_json(row);
  j["index"] = index;
  j["inversion_cpu_time_s"] = shared.prepared.feedforward.cpu_time_s;
  if (progress_->report) {
    const std::lock_guard lock(progress_->mutex);
    progress_->report(++progress_->done, cells_.size(), row);
  }
  return j;
}

Scoreboard ScoreboardStudy::board(const std::vector<json>& rows) const {
  Scoreboard board;
  board.scenario_folder = folder_;
  board.scenarios = scenarios_;
  board.methods = methods_;
  board.inversion_cpu_time_s.assign(scenarios_.size(), NAN);
  for (const json& row : rows) {
    if (!row.is_object() || !row.contains("index") || !row.at("index").is_number_unsigned() ||
        row.at("index").get<std::size_t>() >= cells_.size()) {
      throw InputError("scoreboard: a row without the index of a cell");
    }
    const std::size_t index = row.at("index").get<std::size_t>();
    const ScoreboardCell cell = cells_[index];
    const std::string where = fmt::format("row {}", index);
    board.rows.push_back(scoreboard_row_from_json(row, where));
    if (board.rows.back().scenario != scenarios_[cell.scenario] ||
        board.rows.back().method != methods_[cell.method]) {
      throw InputError(fmt::format("{}: {} x {} is not its cell's {} x {}", where,
                                   board.rows.back().scenario, board.rows.back().method,
                                   scenarios_[cell.scenario], methods_[cell.method]));
    }
    double& inversion = board.inversion_cpu_time_s[cell.scenario];
    if (std::isnan(inversion)) inversion = number_at(row, "inversion_cpu_time_s");
  }
  return board;
}

std::string ScoreboardStudy::table(const std::vector<json>& rows) const {
  return scoreboard_csv(board(rows).rows);
}

json ScoreboardStudy::summary(const std::vector<json>& rows) const {
  std::map<std::string, std::size_t> counts;
  for (const Verdict verdict : all_verdicts()) counts[to_string(verdict)] = 0;
  const Scoreboard b = board(rows);
  for (const ScoreboardRow& row : b.rows) ++counts[to_string(row.verdict)];
  return {{"rows", b.rows.size()}, {"verdicts", counts}};
}

std::vector<std::pair<std::string, std::string>> ScoreboardStudy::extra_files(
    const std::vector<json>& rows) const {
  const Scoreboard b = board(rows);
  // The provenance block says which commit, build and machine made the board (docs/report.md).
  return {{"results.json", with_provenance(to_json(b)).dump(2) + "\n"},
          {"table.md", scoreboard_markdown(b.rows)},
          {"figure_cells.csv", scoreboard_figure_data(b.rows)}};
}

}  // namespace ctol
