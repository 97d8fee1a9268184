// The scoreboard: its schema (every field, its type), a controller that throws gets its row and
// the board goes on, --verify agrees with a fresh file and names an edited number, and the board
// in two shards merged (or over two MPI ranks) gives the files of one run, and the table marks
// the counts that depend on the BLAS.
#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/scoreboard/scoreboard.hpp"
#include "ctol/scoreboard/scoreboard_study.hpp"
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
  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint& command,
                            std::span<const double> own,
                            std::span<double> own_rate) const override {
    if (t > 1.0) throw std::logic_error("this controller throws in flight after 1 s");
    return inner_->evaluate(t, plant, command, own, own_rate);
  }

 private:
  std::unique_ptr<Controller> inner_;
};

}  // namespace

CTOL_REGISTER(ControllerRegistry, {.name = "test_throws_in_design",
                                   .summary = "throws in its design",
                                   .make = make_throwing_design,
                                   .rank = 1000});
CTOL_REGISTER(ControllerRegistry, {.name = "test_throws_in_flight",
                                   .summary = "feedback only, throwing after 1 s of flight",
                                   .make =
                                       [](const DesignContext& c, const json&) {
                                         return std::make_unique<ThrowsInFlight>(
                                             make_controller("feedback_only", c, json::object()));
                                       },
                                   .rank = 1000});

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

// The CPU times, which differ from run to run by nature, and the provenance block (which run,
// when) taken out of a JSON document, wherever they are.
json without_times(json document) {
  if (document.is_object()) {
    for (const char* key : {"cpu_time_s", "inversion_cpu_time_s", "provenance"}) {
      document.erase(key);
    }
    for (auto& [key, value] : document.items()) value = without_times(value);
  } else if (document.is_array()) {
    for (json& value : document) value = without_times(value);
  }
  return document;
}

std::string text_of(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A file of a board's result folder as two runs of the same cells must agree on it: the bytes,
// but the CPU times (the CSV's column emptied) and the provenance.
std::string board_file_without_times(const std::filesystem::path& path) {
  const std::string text = text_of(path);
  const std::string name = path.filename().string();
  if (name == "results.json" || name == "metrics.json") {
    return without_times(json::parse(text)).dump(2);
  }
  std::stringstream in(text);
  std::string out;
  if (name == "rows.jsonl") {
    for (std::string line; std::getline(in, line);)
      out += without_times(json::parse(line)).dump() + "\n";
    return out;
  }
  if (name != "results.csv") return text;
  const std::vector<std::string> columns = scoreboard_csv_columns();
  const auto cpu = static_cast<std::size_t>(
      std::find(columns.begin(), columns.end(), "cpu_time_s") - columns.begin());
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> cells(1);  // RFC 4180: a comma inside quotes is text
    bool quoted = false;
    for (const char c : line) {
      if (c == '"') quoted = !quoted;
      if (c == ',' && !quoted) {
        cells.emplace_back();
      } else {
        cells.back() += c;
      }
    }
    REQUIRE(cells.size() == columns.size());
    cells[cpu].clear();
    out += fmt::format("{}\n", fmt::join(cells, ","));
  }
  return out;
}

const char* const kBoardFiles[] = {"results.json",     "results.csv", "table.md",
                                   "figure_cells.csv", "rows.jsonl",  "metrics.json"};

void require_same_board_files(const std::filesystem::path& a, const std::filesystem::path& b) {
  for (const char* file : kBoardFiles) {
    INFO(a.string() << " vs " << b.string() << ": " << file);
    REQUIRE(std::filesystem::exists(a / file));
    REQUIRE(std::filesystem::exists(b / file));
    CHECK(board_file_without_times(a / file) == board_file_without_times(b / file));
  }
}

// Two short scenarios and three methods: six cells, each shard of two holding cells of both
// scenarios. The command line of a board of them into `out`.
std::string small_board_command(const TemporaryFolder& folder, const std::string& out) {
  write_short_scenario(folder, "short_a", 2.0);
  write_short_scenario(folder, "short_b", 2.5);
  return fmt::format(
      "{}/scoreboard --scenario-folder {} --methods feedback_only,feedforward_feedback,"
      "naive_inversion --out {}",
      CTOL_BINARY_DIR, folder.path().string(), (folder / out).string());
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
      run_scenario(read_scenario_file(file),
                   RunController{"mine", [](const DesignContext& c) {
                                   return std::make_unique<ThrowsInFlight>(
                                       make_controller("feedback_only", c, json::object()));
                                 }});
  CHECK(thrown.row.method == "mine");
  CHECK(thrown.row.verdict == Verdict::controller_error);
  CHECK_FALSE(thrown.result);
}

TEST_CASE("the scoreboard in two shards, merged, gives the files of one run", "[scoreboard]") {
  const TemporaryFolder folder;
  const std::string whole = small_board_command(folder, "whole");
  REQUIRE(run(whole + " --threads 2") == 0);
  REQUIRE(run(small_board_command(folder, "shard0") + " --shard 0/2") == 0);
  REQUIRE(run(small_board_command(folder, "shard1") + " --shard 1/2 --threads 1") == 0);
  CHECK(read_json(folder / "shard0" / "results.json")["rows"].size() == 3);
  const std::string merge =
      fmt::format("{}/merge --out {}", CTOL_BINARY_DIR, (folder / "merged").string());
  // One shard alone is not the board.
  CHECK(run(fmt::format("{} {}", merge, (folder / "shard0").string())) == 1);
  REQUIRE(run(fmt::format("{} {} {}", merge, (folder / "shard1").string(),
                          (folder / "shard0").string())) == 0);
  require_same_board_files(folder / "whole", folder / "merged");
  // A merged row keeps the CPU times of the shard that ran its cell: cells 0, 2 and 4 ran in
  // shard 0, whose first cell is of short_a and its fourth of short_b.
  const json merged = read_json(folder / "merged" / "results.json");
  const json shard0 = read_json(folder / "shard0" / "results.json");
  const json shard1 = read_json(folder / "shard1" / "results.json");
  REQUIRE(merged["rows"].size() == 6);
  for (std::size_t i = 0; i < 6; ++i) {
    const json& from = (i % 2 == 0 ? shard0 : shard1)["rows"][i / 2];
    CHECK(merged["rows"][i]["cpu_time_s"] == from["cpu_time_s"]);
  }
  CHECK(merged["inversion_cpu_time_s"][0] == shard0["inversion_cpu_time_s"][0]);
  CHECK(merged["inversion_cpu_time_s"][1] == shard1["inversion_cpu_time_s"][1]);
  // The merged board is a board: its rows re-run alike.
  CHECK(run(fmt::format("{}/scoreboard --verify {}", CTOL_BINARY_DIR,
                        (folder / "merged" / "results.json").string())) == 0);
  // A shard past the count is a bad command line.
  CHECK(run(small_board_command(folder, "bad") + " --shard 2/2") == 2);
}

TEST_CASE("the scoreboard study's rows make the files from rows alone", "[scoreboard]") {
  const TemporaryFolder folder;
  write_short_scenario(folder, "short_fig6", 2.0);
  ScoreboardOptions options;
  options.scenario_folder = folder.path();
  options.methods = {"feedback_only", "naive_inversion"};
  const ScoreboardStudy study(options);
  REQUIRE(study.case_count() == 2);
  const std::vector<json> rows = {study.compute_row(0), study.compute_row(1)};
  CHECK(rows[1]["index"] == 1);
  CHECK(rows[0]["inversion_cpu_time_s"] == rows[1]["inversion_cpu_time_s"]);  // computed once
  const std::unique_ptr<ScoreboardStudy> recorded =
      ScoreboardStudy::from_settings(study.settings());
  CHECK(fingerprint(*recorded) == fingerprint(study));
  CHECK(recorded->table(rows) == study.table(rows));
  CHECK_THROWS_AS(recorded->compute_row(0), Error);
  // A row of another cell is not read as this one's.
  std::vector<json> swapped = {rows[1]};
  swapped[0]["index"] = 0;
  CHECK_THROWS_AS(study.table(swapped), InputError);
}

TEST_CASE("a scoreboard run resumes the cells of its restart file", "[scoreboard]") {
  const TemporaryFolder folder;
  REQUIRE(run(small_board_command(folder, "first") + " --threads 1") == 0);
  const json metrics = read_json(folder / "first" / "metrics.json");
  std::vector<std::string> lines;
  std::ifstream rows(folder / "first" / "rows.jsonl");
  for (std::string line; std::getline(rows, line);) lines.push_back(line);
  REQUIRE(lines.size() == 6);
  // Cells 0 and 3 done, and a row of cell 0 under the index of cell 1, which is no row of cell 1.
  json misplaced = json::parse(lines[0]);
  misplaced["index"] = 1;
  std::ofstream(folder / "second.partial.jsonl")
      << json{{"ctol_sweep", 1},
              {"study", "scoreboard"},
              {"fingerprint", metrics["sweep"]["fingerprint"]},
              {"shard", "0/1"},
              {"cases", 6}}
             .dump()
      << "\n"
      << lines[0] << "\n"
      << misplaced.dump() << "\n"
      << lines[3] << "\n";
  REQUIRE(run(small_board_command(folder, "second") + " --threads 1") == 0);
  CHECK(!std::filesystem::exists(folder / "second.partial.jsonl"));
  require_same_board_files(folder / "first", folder / "second");
  // The resumed rows are the file's, CPU times and all.
  const json first = read_json(folder / "first" / "results.json");
  const json second = read_json(folder / "second" / "results.json");
  CHECK(second["rows"][0]["cpu_time_s"] == first["rows"][0]["cpu_time_s"]);
  CHECK(second["rows"][3]["cpu_time_s"] == first["rows"][3]["cpu_time_s"]);
}

#ifdef CTOL_HAVE_MPI
TEST_CASE("the scoreboard over 2 MPI ranks gives the files of one thread", "[scoreboard][mpi]") {
  const TemporaryFolder folder;
  REQUIRE(run(small_board_command(folder, "threads") + " --threads 1") == 0);
  // As root mpirun needs to be told twice; two slots on a machine that may report fewer; leak
  // checks of a sanitizer build would flag OpenMPI's own allocations.
  REQUIRE(run(fmt::format("OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 "
                          "ASAN_OPTIONS=detect_leaks=0 {} --oversubscribe -np 2 {} --mpi",
                          CTOL_MPIEXEC, small_board_command(folder, "mpi"))) == 0);
  require_same_board_files(folder / "threads", folder / "mpi");
}
#endif

TEST_CASE("the board's table marks the counts of a controller whose counts depend on the BLAS",
          "[scoreboard]") {
  REQUIRE_FALSE(ControllerRegistry::instance().find("feedback_only").counts_depend_on_blas);
  const auto row_of = [](const std::string& method, bool started) {
    ScoreboardRow row;
    row.scenario = "fig6";
    row.method = method;
    if (started) {
      row.steps = 11084;
      row.rhs_evaluations = 29454;
    }
    return row;
  };
  std::vector<ScoreboardRow> rows = {row_of("feedback_only", true),
                                     row_of("a_controller_of_outside_code", true),
                                     row_of("feedback_only", false)};
  std::vector<std::string> ends = {"| 11084 | 29454 |", "| 11084 | 29454 |", "| - | - |"};
#ifdef CTOL_HAVE_IPOPT
  REQUIRE(ControllerRegistry::instance().find("nonlinear_mpc").counts_depend_on_blas);
  rows.push_back(row_of("nonlinear_mpc", true));
  ends.push_back("| ~11084 | ~29454 |");
  rows.push_back(row_of("nonlinear_mpc", false));
  ends.push_back("| - | - |");
#endif
  std::istringstream lines(scoreboard_markdown(rows));
  std::vector<std::string> table;
  for (std::string line; std::getline(lines, line);) table.push_back(line);
  REQUIRE(table.size() == rows.size() + 2);  // the header and its rule first
  for (std::size_t i = 0; i < rows.size(); ++i) {
    INFO(table[i + 2]);
    CHECK(table[i + 2].ends_with(ends[i]));
  }
}
