// A falsification problem (scenarios/falsification/*.json, docs/falsification.md): a base
// scenario, a requirement (limits of its specification) and an input space, the named
// parameters a falsifier may choose, each within its range. An input is one value per
// parameter, in the order of the file; the scenario it makes is the base scenario with each
// value applied. Read as strictly as a scenario file: an unknown key, a wrong type, a value out
// of range or a missing field is refused with one line naming its JSON path.
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/analysis/specification.hpp"
#include "ctol/scenario/scenario.hpp"

namespace ctol {

// A problem file refused: the file, the JSON path and the reason are data.
class FalsificationProblemError : public InputError {
 public:
  FalsificationProblemError(const std::string& file, const std::string& path,
                            const std::string& reason);
  const std::string& file() const { return file_; }
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_, path_, reason_;
};

// What a parameter of the input space changes.
enum class InputKind {
  scenario_number,    // a number of the scenario document at a dotted path
                      // ("command.parameters.height_m")
  initial_offset,     // an offset of one component of the initial state, SI
  coefficient_error,  // the relative error e of one coefficient of the flown aircraft (x (1 + e))
  gust_u,             // u_g at one control point of the wind signal, m/s
  gust_w,             // w_g at one control point, m/s
};

struct InputParameter {
  std::string name{};  // unique in the problem
  InputKind kind = InputKind::scenario_number;
  // scenario_number: the dotted path; initial_offset: the state component (x_m, x_dot_mps, z_m,
  // z_dot_mps, theta_rad, theta_dot_radps); coefficient_error: the coefficient's name
  // (perturbed_coefficient_names()); gusts: empty.
  std::string target{};
  std::size_t point = 0;  // gusts: the control point, 0 .. points - 1
  double min = 0.0;
  double max = 0.0;
};

struct FalsificationProblem {
  std::string name;  // the file's name without ".json"
  std::filesystem::path file;
  std::string description;
  // The base scenario: its file (its folder resolves the paths in it) and its document with the
  // problem's fixed changes ("set") applied.
  std::filesystem::path scenario_file;
  std::shared_ptr<const nlohmann::json> scenario_document;
  // The requirement: the limits of the scenario's specification it keeps, by their paths
  // (LimitMargin::limit); empty: every limit the specification sets.
  std::vector<std::string> limits;
  std::vector<InputParameter> inputs;
  std::size_t gust_points = 0;  // control points of u_g and of w_g (0: no wind signal)
  // How far a re-simulated robustness may be from the recorded one (the validator's tolerance).
  double robustness_tolerance = 1e-6;
  // Points per input of the brute-force grid evaluated beside the falsifiers (empty: none).
  std::vector<std::size_t> grid;
  // The file as read, and the base scenario's document before "set" (for the results, and to
  // rebuild the problem from them).
  std::shared_ptr<const nlohmann::json> document;
  std::shared_ptr<const nlohmann::json> base_scenario_document;
};

// Reads and checks a problem file: FalsificationProblemError ("falsification problem 'F':
// inputs[2].min: ...")
// for anything refused. The base scenario is read and checked with it, with every parameter at
// its lower and at its upper bound.
FalsificationProblem read_falsification_problem(const std::filesystem::path& file);
// The same from a parsed document; `file` names it in errors and gives the folder of its paths.
// `scenario_document`: the base scenario's own document instead of its file (a problem rebuilt
// from the results that recorded both); null: read from the file the problem names.
FalsificationProblem falsification_problem_from_json(
    const nlohmann::json& document, const std::filesystem::path& file,
    const nlohmann::json* scenario_document = nullptr);
// Every *.json of `folder`, by name.
std::vector<FalsificationProblem> read_falsification_problems(const std::filesystem::path& folder);

// The scenario of one input (one value per parameter, in the order of `problem.inputs`).
// InputError for an input of another length or with a value outside its range, or a scenario
// the values make that its checks refuse.
Scenario scenario_of_input(const FalsificationProblem& problem, const std::vector<double>& input);

// True when no parameter changes the command or the duration: every input then flies the base
// command, and one stable inversion serves them all.
bool command_is_fixed(const FalsificationProblem& problem);

// The robustness of a run judged by the problem's requirement: the smallest relative margin of
// its limits (negative: violated). A run that did not finish (diverged, the inversion or the
// design failed) violates the requirement whatever its margins: its robustness is the smaller
// of -1 and the smallest relative margin its samples have. NaN margins (no sample to judge) are
// left out; a finished run with none left has robustness +infinity.
double requirement_robustness(const FalsificationProblem& problem,
                              const SpecificationEvaluation& evaluation);

// The limits a specification sets, by their paths (LimitMargin::limit), in the order of its
// margins.
std::vector<std::string> limit_paths(const Specification& specification);

nlohmann::json to_json(const InputParameter& parameter);
const char* to_string(InputKind kind);

}  // namespace ctol
