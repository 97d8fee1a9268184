// The scoreboard program: its command line, the files it writes (through a ResultFolder,
// committed whole), the progress line, and --verify. main() is in ctol::scoreboard_main, so the
// suite's `scoreboard` and an outside project's program are this one function.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/results/provenance.hpp"
#include "ctol/results/result_folder.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scoreboard/scoreboard.hpp"

namespace ctol {
namespace {

constexpr int kBadCommandLine = 2;
constexpr int kRunFailed = 1;

struct CommandLine {
  std::filesystem::path scenario_folder;
  bool scenario_folder_given = false;  // --verify: else the folder the results file names
  std::filesystem::path out;
  std::vector<std::string> scenarios, methods;
  std::optional<std::filesystem::path> verify;
  double tolerance = 1e-9;
  unsigned threads = 0;
  bool list_methods = false;
  bool help = false;
};

// A command-line value refused: exit 2.
struct UsageError {
  std::string message;
};

std::string usage(const std::filesystem::path& folder, const std::filesystem::path& out) {
  return fmt::format(
      "Usage: scoreboard [OPTIONS]\n"
      "Every scenario file with every registered controller, judged by the scenario's\n"
      "specification: results.csv, results.json (schema version {}), table.md and the figure's\n"
      "cells (docs/scoreboard.md).\n\n"
      "Options:\n"
      "  --scenario-folder DIR  the scenario files (*.json) (default: {})\n"
      "  --scenarios LIST       only these scenarios (file names without .json, comma-separated)\n"
      "  --methods LIST         only these registered controllers (comma-separated)\n"
      "  --list-methods         print every registered controller with its parameters, and exit\n"
      "  --out DIR              result folder (default: {})\n"
      "  --threads N            runs side by side (default: the machine's cores)\n"
      "  --verify FILE          re-run every row of a results.json (its scenarios from the folder\n"
      "                         it names, or --scenario-folder) and report each field that\n"
      "                         differs (exit 1 when any does); writes nothing\n"
      "  --tolerance X          --verify: relative difference allowed (default: 1e-09)\n"
      "  -h, --help             print this and exit\n",
      kScoreboardSchemaVersion, folder.string(), out.string());
}

std::vector<std::string> split_list(const std::string& option, const std::string& text) {
  std::vector<std::string> names;
  std::stringstream in(text);
  for (std::string name; std::getline(in, name, ',');) {
    if (name.empty()) throw UsageError{option + ": an empty name in '" + text + "'"};
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw UsageError{fmt::format("{}: '{}' is listed twice", option, name)};
    }
    names.push_back(name);
  }
  if (names.empty()) throw UsageError{option + ": the list is empty"};
  return names;
}

double number_of(const std::string& option, const std::string& text, double low, double high) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !(value >= low && value <= high)) {
    throw UsageError{fmt::format("{}: '{}' is not a number in [{}, {}]", option, text, low, high)};
  }
  return value;
}

CommandLine parse(int argc, char** argv, CommandLine line) {
  for (int i = 1; i < argc; ++i) {
    const std::string option = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw UsageError{option + ": a value is needed"};
      return argv[++i];
    };
    if (option == "-h" || option == "--help") {
      line.help = true;
    } else if (option == "--list-methods") {
      line.list_methods = true;
    } else if (option == "--scenario-folder") {
      line.scenario_folder = value();
      line.scenario_folder_given = true;
    } else if (option == "--scenarios") {
      line.scenarios = split_list(option, value());
    } else if (option == "--methods") {
      line.methods = split_list(option, value());
    } else if (option == "--out") {
      line.out = value();
      if (line.out.empty()) throw UsageError{"--out: an empty path"};
    } else if (option == "--threads") {
      line.threads = static_cast<unsigned>(number_of(option, value(), 1, 256));
    } else if (option == "--verify") {
      line.verify = value();
    } else if (option == "--tolerance") {
      line.tolerance = number_of(option, value(), 0.0, 1.0);
    } else {
      throw UsageError{"unknown option '" + option + "' (--help lists them)"};
    }
  }
  return line;
}

// Names that are not registered are a bad command line, found before any work.
void check_methods(const std::vector<std::string>& methods) {
  for (const std::string& name : methods) {
    if (!ControllerRegistry::instance().contains(name)) {
      throw UsageError{fmt::format("--methods: unknown method '{}' (known: {})", name,
                                   detail::join_names(ControllerRegistry::instance().names()))};
    }
  }
}

// "[12/35] fig6 x feedback_only: pass", rewritten in place; only on a terminal.
class ProgressLine {
 public:
  ProgressLine() : on_terminal_(isatty(STDERR_FILENO) == 1) {}
  void show(const std::string& text) {
    if (!on_terminal_) return;
    std::fprintf(stderr, "\r\033[K%s", text.c_str());
    std::fflush(stderr);
  }
  ~ProgressLine() {
    if (on_terminal_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  bool on_terminal_;
};

int run_board(const CommandLine& line) {
  check_result_folder_target(line.out);
  ScoreboardOptions options;
  options.scenario_folder = line.scenario_folder;
  options.scenarios = line.scenarios;
  options.methods = line.methods;
  options.threads = line.threads;
  ProgressLine progress;
  options.progress = [&](std::size_t done, std::size_t total, const ScoreboardRow& row) {
    progress.show(fmt::format("scoreboard: [{}/{}] {} x {}: {}", done, total, row.scenario,
                              row.method, to_string(row.verdict)));
  };
  const Scoreboard board = run_scoreboard(options);
  ResultFolder folder(line.out, "scoreboard");
  // The provenance block says which commit, build and machine made the board (docs/report.md).
  write_json(folder.file("results.json"), with_provenance(to_json(board)));
  write_file_atomically(folder.file("results.csv"), scoreboard_csv(board.rows));
  write_file_atomically(folder.file("table.md"), scoreboard_markdown(board.rows));
  write_file_atomically(folder.file("figure_cells.csv"), scoreboard_figure_data(board.rows));
  folder.commit();
  double cpu = 0.0;
  for (const ScoreboardRow& row : board.rows) cpu += row.cpu_time_s;
  fmt::print("{}\n", scoreboard_markdown(board.rows));
  fmt::print(
      "scoreboard: {} scenarios x {} methods = {} runs in {:.1f} s wall, {:.1f} s CPU in "
      "the runs; results in {}\n",
      board.scenarios.size(), board.methods.size(), board.rows.size(), board.wall_time_s, cpu,
      line.out.string());
  return 0;
}

int run_verify(const CommandLine& line) {
  const nlohmann::json results = read_json(*line.verify);
  ProgressLine progress;
  const std::vector<ScoreboardDifference> differences = verify_scoreboard(
      results, line.scenario_folder_given ? line.scenario_folder : std::filesystem::path(),
      line.tolerance, line.threads, [&](std::size_t done, std::size_t total) {
        progress.show(fmt::format("scoreboard --verify: [{}/{}]", done, total));
      });
  for (const ScoreboardDifference& d : differences) {
    fmt::print("differs: {} x {}: {}: recorded {}, re-run {}\n", d.scenario, d.method, d.field,
               d.recorded, d.rerun);
  }
  const std::size_t rows = results["rows"].size();
  if (!differences.empty()) {
    fmt::print("scoreboard --verify: {} field(s) differ in {} rows of {}\n", differences.size(),
               rows, line.verify->string());
    return kRunFailed;
  }
  fmt::print("scoreboard --verify: all {} rows of {} agree (relative tolerance {})\n", rows,
             line.verify->string(), line.tolerance);
  return 0;
}

// The default result folder: results/scoreboard beside the program (build/results/scoreboard
// for the suite's build).
std::filesystem::path default_out() {
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) return "results/scoreboard";
  return self.parent_path() / "results" / "scoreboard";
}

}  // namespace

int scoreboard_main(int argc, char** argv, const std::filesystem::path& default_scenario_folder) {
  remove_staging_on_termination_signals();
  CommandLine line;
  line.scenario_folder = default_scenario_folder;
  line.out = default_out();
  try {
    line = parse(argc, argv, line);
    check_methods(line.methods);
  } catch (const UsageError& e) {
    fmt::print(stderr, "scoreboard: error: {}\n", e.message);
    return kBadCommandLine;
  }
  if (line.help) {
    fmt::print("{}", usage(default_scenario_folder, default_out()));
    return 0;
  }
  try {
    if (line.list_methods) {
      fmt::print("{}", describe_registry(ControllerRegistry::instance()));
      return 0;
    }
    return line.verify ? run_verify(line) : run_board(line);
  } catch (const std::exception& e) {
    std::string message = e.what();
    std::replace(message.begin(), message.end(), '\n', ' ');
    fmt::print(stderr, "scoreboard: error: {}\n", message);
    return kRunFailed;
  }
}

}  // namespace ctol
