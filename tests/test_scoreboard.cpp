// The scoreboard: its schema (every field, its type), a controller that throws gets its row and
// the board goes on, and --verify agrees with a fresh file and names an edited number.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/results/results_io.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/scoreboard/scoreboard.hpp"
#include "temporary_folder.hpp"

using namespace ctol;
using nlohmann::json;

namespace {

// A controller whose design throws an exception of its own (not a ctol::Error).
std::unique_ptr<Controller> make_throwing_design(const DesignContext&, const json&) {
  throw std::runtime_error("the design of this controller always throws");
}

// A controller that flies feedback only for one second, then throws from evaluate().
class ThrowsInFlight final : public Controller {
 public:
  explicit ThrowsInFlight(std::unique_ptr<Controller> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return "test_throws_in_flight"; }
  json parameters() const override { return json::object(); }
  const Command& command() const override { return inner_->command(); }
  ControllerOutput evaluate(double t, const Measurement& plant, std::span<const double> own,
                            std::span<double> own_rate) const override {
    if (t > 1.0) throw std::logic_error("this controller throws in flight after 1 s");
    return inner_->evaluate(t, plant, own, own_rate);
  }

 private:
  std::unique_ptr<Controller> inner_;
};

}  // namespace

CTOL_REGISTER_CONTROLLER("test_throws_in_design", make_throwing_design);
CTOL_REGISTER_CONTROLLER("test_throws_in_flight", [](const DesignContext& c, const json&) {
  return std::make_unique<ThrowsInFlight>(make_controller("feedback_only", c, json::object()));
});

namespace {

// The paper's Fig 6 scenario cut to `duration_s`, with its settled-error limit from 1 s, in a
// folder of its own.
void write_short_scenario(const TemporaryFolder& folder, const std::string& name,
                          double duration_s) {
  json document = read_json(std::filesystem::path(CTOL_SOURCE_DIR) / "scenarios" / "fig6.json");
  document["duration_s"] = duration_s;
  document["spec"]["settled_error"]["after_s"] = 1.0;
  std::ofstream(folder / (name + ".json")) << document.dump(2);
}

Scoreboard short_board(const TemporaryFolder& folder, std::vector<std::string> methods) {
  write_short_scenario(folder, "short_fig6", 3.0);
  ScoreboardOptions options;
  options.scenario_folder = folder.path();
  options.methods = std::move(methods);
  return run_scoreboard(options);
}

int run(const std::string& command) {
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

TEST_CASE("every field of a scoreboard row is present with its type", "[scoreboard]") {
  const TemporaryFolder folder;
  const Scoreboard board = short_board(folder, {"feedback_only", "test_throws_in_design"});
  const json document = to_json(board);
  CHECK(document["schema"] == "ctol-scoreboard");
  CHECK(document["schema_version"] == kScoreboardSchemaVersion);
  REQUIRE(document["rows"].size() == 2);
  for (const json& row : document["rows"]) {
    for (const char* text :
         {"scenario", "method", "verdict", "message", "worst_limit", "worst_unit"}) {
      INFO(text);
      CHECK(row.at(text).is_string());
    }
    for (const char* number :
         {"failed_at_s", "worst_margin", "worst_relative_margin", "simulated_s",
          "max_total_error_m", "rms_total_error_m", "peak_thrust_to_weight", "min_thrust_to_weight",
          "peak_elevator_deg", "peak_elevator_rate_degps", "min_angle_of_attack_deg",
          "max_angle_of_attack_deg", "min_load_factor_g", "max_load_factor_g", "cpu_time_s"}) {
      INFO(number);
      CHECK((row.at(number).is_number() || row.at(number).is_null()));
    }
    CHECK((row.at("steps").is_number_integer() || row.at("steps").is_null()));
    CHECK((row.at("rhs_evaluations").is_number_integer() || row.at("rhs_evaluations").is_null()));
    CHECK(row.at("margins").is_array());
    CHECK(row.size() == 24);  // no field more than the schema's
  }
  const json& flown = document["rows"][0];
  CHECK(flown["method"] == "feedback_only");
  CHECK(flown["max_total_error_m"].is_number());
  CHECK(flown["steps"].get<long>() > 0);
  CHECK(flown["rhs_evaluations"].get<long>() >= flown["steps"].get<long>());
  // The Fig 6 spec: the error, settled error, alpha max, n_z, pitch, thrust and elevator
  // min and max.
  CHECK(flown["margins"].size() == 11);
  for (const json& m : flown["margins"]) {
    CHECK(m.at("limit").is_string());
    CHECK(m.at("margin").is_number());
    CHECK(m.at("worst_time_s").is_number());
  }
  // The row reads back as it was written.
  const ScoreboardRow back = scoreboard_row_from_json(flown, "rows[0]");
  CHECK(scoreboard_row_differences(board.rows[0], back, 0.0).empty());
  CHECK(to_json(back) == flown);

  // The CSV: the fixed columns, one line per row, as many cells as columns.
  const std::string csv = scoreboard_csv(board.rows);
  const std::vector<std::string> columns = scoreboard_csv_columns();
  CHECK(csv.substr(0, csv.find('\n')) == fmt::format("{}", fmt::join(columns, ",")));
  CHECK(std::count(csv.begin(), csv.end(), '\n') == 3);
  const std::size_t start = csv.find('\n') + 1;
  const std::string first = csv.substr(start, csv.find('\n', start) - start);
  CHECK(std::count(first.begin(), first.end(), ',') == static_cast<long>(columns.size()) - 1);
}

TEST_CASE("a controller that throws gets controller_error and the board goes on", "[scoreboard]") {
  const TemporaryFolder folder;
  const Scoreboard board =
      short_board(folder, {"test_throws_in_flight", "feedback_only", "test_throws_in_design"});
  REQUIRE(board.rows.size() == 3);
  const auto row_of = [&](const std::string& method) {
    return *std::find_if(board.rows.begin(), board.rows.end(),
                         [&](const ScoreboardRow& r) { return r.method == method; });
  };
  const ScoreboardRow design = row_of("test_throws_in_design");
  CHECK(design.verdict == Verdict::controller_error);
  CHECK(design.message == "the design of this controller always throws");
  CHECK(std::isnan(design.max_total_error_m));
  CHECK(!design.steps);
  const ScoreboardRow flight = row_of("test_throws_in_flight");
  CHECK(flight.verdict == Verdict::controller_error);
  CHECK(flight.message == "this controller throws in flight after 1 s");
  const ScoreboardRow flown = row_of("feedback_only");
  CHECK((flown.verdict == Verdict::pass || flown.verdict == Verdict::fail));
  CHECK(flown.simulated_s == Approx(3.0));
}

TEST_CASE("a re-run agrees with a fresh results file and names an edited number", "[scoreboard]") {
  const TemporaryFolder folder;
  const Scoreboard board = short_board(folder, {"naive_inversion", "feedback_only"});
  json document = to_json(board);
  CHECK(verify_scoreboard(document).empty());

  document["rows"][1]["max_total_error_m"] =
      document["rows"][1]["max_total_error_m"].get<double>() * (1.0 + 1e-6);
  document["rows"][0]["margins"][0]["margin"] = 123.0;
  const std::vector<ScoreboardDifference> differences = verify_scoreboard(document);
  REQUIRE(differences.size() == 2);
  CHECK(differences[0].method == "naive_inversion");
  CHECK(differences[0].field == "margins.max_total_error_m.margin");
  CHECK(differences[0].recorded == "123");
  CHECK(differences[1].scenario == "short_fig6");
  CHECK(differences[1].method == "feedback_only");
  CHECK(differences[1].field == "max_total_error_m");
  // Within a tolerance wider than the edit, the number agrees.
  CHECK(verify_scoreboard(document, {}, 1e-5).size() == 1);

  document["schema_version"] = 2;
  CHECK_THROWS_AS(verify_scoreboard(document), InputError);
}

TEST_CASE("the scoreboard program writes its files, and --verify exits 1 on an edited number",
          "[scoreboard]") {
  const TemporaryFolder folder;
  write_short_scenario(folder, "short_fig6", 2.0);
  const std::string program = fmt::format("{}/scoreboard", CTOL_BINARY_DIR);
  const std::filesystem::path out = folder / "board";
  const std::string board_command =
      fmt::format("{} --scenario-folder {} --methods feedback_only --out {}", program,
                  folder.path().string(), out.string());
  REQUIRE(run(board_command) == 0);
  for (const char* file : {"results.json", "results.csv", "table.md", "figure_cells.csv"}) {
    CHECK(std::filesystem::exists(out / file));
  }
  const std::string results = (out / "results.json").string();
  CHECK(run(fmt::format("{} --verify {}", program, results)) == 0);

  json document = read_json(results);
  document["rows"][0]["rms_total_error_m"] = 1e3;
  const std::filesystem::path edited = folder / "edited.json";
  std::ofstream(edited) << document.dump(2);
  CHECK(run(fmt::format("{} --verify {}", program, edited.string())) == 1);

  // Bad command lines: exit 2, and the result folder stays as it was.
  const json before = read_json(out / "results.json");
  CHECK(run(board_command + " --methods no_such_method") == 2);
  CHECK(run(board_command + " --threads 0") == 2);
  CHECK(run(board_command + " --scenarios no_such_scenario") == 1);
  CHECK(read_json(out / "results.json") == before);
}

TEST_CASE("run_scenario flies a scenario as a scoreboard cell does and keeps its samples",
          "[scoreboard]") {
  const TemporaryFolder folder;
  write_short_scenario(folder, "short_fig6", 3.0);
  const std::filesystem::path file = folder / "short_fig6.json";
  const ScoreboardRow cell = run_scoreboard_cell(file, "feedforward_feedback");
  const ScenarioRun run =
      run_scenario(read_scenario_file(file), "feedforward_feedback", json::object());
  CHECK(scoreboard_row_differences(cell, run.row, 0.0).empty());
  REQUIRE(run.result);
  CHECK(run.result->samples.size() == 301);
  CHECK(tracking_metrics(*run.result).max_total_error_m == cell.max_total_error_m);
  // Parameters reach the design, and a bad one is refused before the run.
  const ScenarioRun other =
      run_scenario(read_scenario_file(file), "feedforward_feedback", json{{"eps1", 0.5}});
  CHECK(other.row.max_total_error_m != cell.max_total_error_m);
  CHECK_THROWS_AS(run_scenario(read_scenario_file(file), "feedforward_feedback", json{{"k", 1}}),
                  ParameterError);
  // A factory's controller that throws in flight gets its row, with no samples.
  const ScenarioRun thrown =
      run_scenario(read_scenario_file(file), "mine", [](const DesignContext& c) {
        return std::make_unique<ThrowsInFlight>(
            make_controller("feedback_only", c, json::object()));
      });
  CHECK(thrown.row.method == "mine");
  CHECK(thrown.row.verdict == Verdict::controller_error);
  CHECK_FALSE(thrown.result);
}
