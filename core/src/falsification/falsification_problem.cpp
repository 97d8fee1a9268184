#include "ctol/falsification/falsification_problem.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/input_text.hpp"
#include "ctol/foundation/registry.hpp"
#include "ctol/model/dynamics.hpp"
#include "ctol/model/perturbation.hpp"
#include "ctol/model/wind_signal.hpp"
#include "ctol/results/input_file_limits.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/results/strict_json.hpp"
#include "ctol/scenario/flight.hpp"

namespace ctol {

namespace {

using nlohmann::json;

constexpr int kMaxProblemDepth = 16;
constexpr std::size_t kMaxInputs = 200;
constexpr std::size_t kMaxGustPoints = 50;
constexpr std::size_t kMaxGridPoints = 100;
constexpr double kMaxGustMps = 50.0;

constexpr std::array<const char*, 6> kStateComponents = {
    "x_m", "x_dot_mps", "z_m", "z_dot_mps", "theta_rad", "theta_dot_radps"};

// A refusal at a JSON path of the problem file, made into the file's error by the caller.
struct Refusal {
  std::string path, reason;
};

[[noreturn]] void refuse(std::string path, std::string reason) {
  throw Refusal{std::move(path), std::move(reason)};
}

void only_keys(const json& object, const std::string& path, std::set<std::string> allowed) {
  if (!object.is_object()) refuse(path, "must be an object, not " + json_type_in_words(object));
  for (const auto& [key, value] : object.items()) {
    if (!allowed.count(key)) refuse(json_path(path, key), "unknown key");
  }
}

const json& member(const json& object, const std::string& path, const char* key) {
  if (!object.contains(key)) refuse(json_path(path, key), "missing");
  return object[key];
}

std::string text_at(const json& object, const std::string& path, const char* key) {
  const json& value = member(object, path, key);
  if (!value.is_string()) {
    refuse(json_path(path, key), "must be a string, not " + json_type_in_words(value));
  }
  return value.get<std::string>();
}

double number_at(const json& object, const std::string& path, const char* key, double low,
                 double high) {
  const json& value = member(object, path, key);
  if (!value.is_number()) {
    refuse(json_path(path, key), "must be a number, not " + json_type_in_words(value));
  }
  const double x = value.get<double>();
  if (!(std::isfinite(x) && x >= low && x <= high)) {
    refuse(json_path(path, key), fmt::format("{} is outside [{}, {}]", x, low, high));
  }
  return x;
}

std::size_t count_at(const json& value, const std::string& path, std::size_t low,
                     std::size_t high) {
  const bool whole =
      value.is_number_unsigned() || (value.is_number_integer() && value.get<std::int64_t>() >= 0);
  if (!whole || value.get<std::uint64_t>() < low || value.get<std::uint64_t>() > high) {
    refuse(path, fmt::format("must be a whole number in [{}, {}]", low, high));
  }
  return static_cast<std::size_t>(value.get<std::uint64_t>());
}

// The number at a dotted path of a scenario document, to be set: its parent must be an object.
json& slot_at(json& document, const std::string& dotted, const std::string& where) {
  json* node = &document;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    const std::string key = dotted.substr(start, dot == std::string::npos ? dot : dot - start);
    if (key.empty() || !node->is_object()) {
      refuse(where, fmt::format("{} is no place in the scenario", quoted_excerpt(dotted)));
    }
    if (dot == std::string::npos) return (*node)[key];
    if (!node->contains(key)) {
      refuse(where, fmt::format("{} is no place in the scenario", quoted_excerpt(dotted)));
    }
    node = &(*node)[key];
    start = dot + 1;
  }
}

std::size_t index_of(const auto& names, const std::string& name) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (name == names[i]) return i;
  }
  return names.size();
}

std::string joined(const auto& names) {
  std::string text;
  for (const auto& n : names) text += (text.empty() ? "" : ", ") + std::string(n);
  return text;
}

InputParameter read_input(const json& entry, const std::string& path) {
  only_keys(entry, path, {"name", "min", "max", "path", "initial_state", "coefficient_error"});
  InputParameter p;
  p.name = text_at(entry, path, "name");
  if (const std::string problem = registered_name_problem(p.name); !problem.empty()) {
    refuse(json_path(path, "name"), "the input " + problem);
  }
  p.min = number_at(entry, path, "min", -1e9, 1e9);
  p.max = number_at(entry, path, "max", -1e9, 1e9);
  if (!(p.min < p.max)) refuse(json_path(path, "max"), "must be greater than min");
  const int targets = int(entry.contains("path")) + int(entry.contains("initial_state")) +
                      int(entry.contains("coefficient_error"));
  if (targets != 1) {
    refuse(path, "needs exactly one of \"path\", \"initial_state\", \"coefficient_error\"");
  }
  if (entry.contains("path")) {
    p.kind = InputKind::scenario_number;
    p.target = text_at(entry, path, "path");
  } else if (entry.contains("initial_state")) {
    p.kind = InputKind::initial_offset;
    p.target = text_at(entry, path, "initial_state");
    if (index_of(kStateComponents, p.target) == kStateComponents.size()) {
      refuse(json_path(path, "initial_state"), "one of " + joined(kStateComponents));
    }
  } else {
    p.kind = InputKind::coefficient_error;
    p.target = text_at(entry, path, "coefficient_error");
    if (index_of(perturbed_coefficient_names(), p.target) == kPerturbedCoefficients) {
      refuse(json_path(path, "coefficient_error"),
             "one of " + joined(perturbed_coefficient_names()));
    }
    if (p.min <= -1.0) refuse(json_path(path, "min"), "a relative error must be above -1");
  }
  return p;
}

// The wind signal's parameters: u_g_1 .. u_g_N, then w_g_1 .. w_g_N.
void read_gusts(const json& gusts, FalsificationProblem& problem) {
  const std::string path = "gusts";
  only_keys(gusts, path, {"points", "u_g_max_mps", "w_g_max_mps"});
  problem.gust_points = count_at(member(gusts, path, "points"), "gusts.points", 1, kMaxGustPoints);
  const double u_max = number_at(gusts, path, "u_g_max_mps", 0.0, kMaxGustMps);
  const double w_max = number_at(gusts, path, "w_g_max_mps", 0.0, kMaxGustMps);
  for (const auto& [kind, bound, prefix] : {std::tuple{InputKind::gust_u, u_max, "u_g_"},
                                            std::tuple{InputKind::gust_w, w_max, "w_g_"}}) {
    for (std::size_t k = 0; k < problem.gust_points; ++k) {
      problem.inputs.push_back({.name = prefix + std::to_string(k + 1),
                                .kind = kind,
                                .point = k,
                                .min = -bound,
                                .max = bound});
    }
  }
}

void read_requirement(const json& requirement, FalsificationProblem& problem) {
  only_keys(requirement, "requirement", {"limits"});
  const json& limits = member(requirement, "requirement", "limits");
  if (!limits.is_array() || limits.empty()) {
    refuse("requirement.limits", "must be an array of at least one limit's path");
  }
  for (std::size_t i = 0; i < limits.size(); ++i) {
    const std::string where = fmt::format("requirement.limits[{}]", i);
    if (!limits[i].is_string())
      refuse(where, "must be a string, not " + json_type_in_words(limits[i]));
    problem.limits.push_back(limits[i].get<std::string>());
  }
}

void read_grid(const json& grid, FalsificationProblem& problem) {
  if (!grid.is_array() || grid.size() != problem.inputs.size()) {
    refuse("grid", fmt::format("must be an array of {} point counts, one per input",
                               problem.inputs.size()));
  }
  for (std::size_t i = 0; i < grid.size(); ++i) {
    problem.grid.push_back(count_at(grid[i], fmt::format("grid[{}]", i), 2, kMaxGridPoints));
  }
}

// "set": fixed changes of the base scenario, before any input.
void apply_set(const json& set, json& scenario) {
  if (!set.is_object()) refuse("set", "must be an object, not " + json_type_in_words(set));
  for (const auto& [dotted, value] : set.items())
    slot_at(scenario, dotted, json_path("set", dotted)) = value;
}

// Every parameter at its bounds makes a scenario the scenario's checks accept; the requirement
// names limits its specification sets; the names are unique.
void check_against_scenario(const FalsificationProblem& problem) {
  std::set<std::string> names;
  for (std::size_t i = 0; i < problem.inputs.size(); ++i) {
    const InputParameter& p = problem.inputs[i];
    if (!names.insert(p.name).second) {
      refuse(fmt::format("inputs[{}].name", i), quoted_excerpt(p.name) + " is given twice");
    }
    if (p.kind == InputKind::scenario_number) {
      json copy = *problem.scenario_document;
      json& slot = slot_at(copy, p.target, fmt::format("inputs[{}].path", i));
      if (!slot.is_null() && !slot.is_number()) {
        refuse(fmt::format("inputs[{}].path", i), "the scenario has no number there");
      }
    }
  }
  for (const bool upper : {false, true}) {
    std::vector<double> input;
    for (const InputParameter& p : problem.inputs) input.push_back(upper ? p.max : p.min);
    try {
      const Scenario s = scenario_of_input(problem, input);
      const std::vector<std::string> known = limit_paths(run_specification(s));
      for (std::size_t i = 0; i < problem.limits.size(); ++i) {
        if (index_of(known, problem.limits[i]) == known.size()) {
          refuse(fmt::format("requirement.limits[{}]", i),
                 quoted_excerpt(problem.limits[i]) + " is no limit of the scenario's spec (" +
                     joined(known) + ")");
        }
      }
      if (problem.gust_points > 0 && s.disturbance.intensity != TurbulenceIntensity::none) {
        refuse("gusts", "the base scenario has turbulence already");
      }
    } catch (const InputError& e) {
      refuse(upper ? "inputs (every one at its max)" : "inputs (every one at its min)", e.what());
    }
  }
}

FalsificationProblem read_problem(const json& document, const std::filesystem::path& file,
                                  const json* scenario_document) {
  only_keys(document, "",
            {"description", "scenario", "set", "requirement", "robustness_tolerance", "grid",
             "inputs", "gusts"});
  FalsificationProblem problem;
  problem.name = file.stem().string();
  problem.file = file;
  problem.document = std::make_shared<const json>(document);
  problem.description = text_at(document, "", "description");
  problem.scenario_file = file.parent_path() / text_at(document, "", "scenario");
  json scenario =
      scenario_document ? *scenario_document : read_scenario_document(problem.scenario_file);
  problem.base_scenario_document = std::make_shared<const json>(scenario);
  if (document.contains("set")) apply_set(document["set"], scenario);
  problem.scenario_document = std::make_shared<const json>(std::move(scenario));
  if (document.contains("requirement")) read_requirement(document["requirement"], problem);
  if (document.contains("robustness_tolerance")) {
    problem.robustness_tolerance = number_at(document, "", "robustness_tolerance", 1e-15, 1.0);
  }
  if (document.contains("inputs")) {
    const json& inputs = document["inputs"];
    if (!inputs.is_array() || inputs.size() > kMaxInputs) {
      refuse("inputs", fmt::format("must be an array of at most {} inputs", kMaxInputs));
    }
    for (std::size_t i = 0; i < inputs.size(); ++i) {
      problem.inputs.push_back(read_input(inputs[i], fmt::format("inputs[{}]", i)));
    }
  }
  if (document.contains("gusts")) read_gusts(document["gusts"], problem);
  if (problem.inputs.empty()) refuse("inputs", "the problem has no input to search");
  if (document.contains("grid")) read_grid(document["grid"], problem);
  check_against_scenario(problem);
  return problem;
}

// The coefficients of the flown aircraft with the input's relative errors.
void apply_coefficient_errors(const FalsificationProblem& problem, const std::vector<double>& input,
                              Scenario& s) {
  AerodynamicFactors factors;
  factors.fill(1.0);
  bool any = false;
  for (std::size_t i = 0; i < input.size(); ++i) {
    const InputParameter& p = problem.inputs[i];
    if (p.kind != InputKind::coefficient_error) continue;
    factors[index_of(perturbed_coefficient_names(), p.target)] = 1.0 + input[i];
    any = true;
  }
  if (any) s.flown_aircraft = perturb(s.flown_aircraft, factors, "falsification input");
}

void apply_initial_offsets(const FalsificationProblem& problem, const std::vector<double>& input,
                           Scenario& s) {
  State offset = State::Zero();
  bool any = false;
  for (std::size_t i = 0; i < input.size(); ++i) {
    const InputParameter& p = problem.inputs[i];
    if (p.kind != InputKind::initial_offset) continue;
    offset[static_cast<Eigen::Index>(index_of(kStateComponents, p.target))] += input[i];
    any = true;
  }
  if (!any) return;
  const double g = scale(s.flown_aircraft).g;
  s.given_initial_state_si = state_to_si(initial_state(s), g) + offset;
  s.initial_state = InitialStateKind::given;
}

void apply_gusts(const FalsificationProblem& problem, const std::vector<double>& input,
                 Scenario& s) {
  if (problem.gust_points == 0) return;
  std::vector<double> u(problem.gust_points, 0.0), w(problem.gust_points, 0.0);
  for (std::size_t i = 0; i < input.size(); ++i) {
    const InputParameter& p = problem.inputs[i];
    if (p.kind == InputKind::gust_u) u[p.point] = input[i];
    if (p.kind == InputKind::gust_w) w[p.point] = input[i];
  }
  s.wind_signal = std::make_shared<const ControlPointWind>(u, w, s.duration_s);
}

}  // namespace

FalsificationProblemError::FalsificationProblemError(const std::string& file,
                                                     const std::string& path,
                                                     const std::string& reason)
    : InputError(fmt::format(
          "falsification problem {}: {}: {}", quoted_excerpt(file, kMaxQuotedPathChars),
          path.empty() ? std::string("(top level)") : escaped_excerpt(path, kMaxQuotedPathChars),
          reason)),
      file_(file),
      path_(path),
      reason_(reason) {}

FalsificationProblem falsification_problem_from_json(const json& document,
                                                     const std::filesystem::path& file,
                                                     const json* scenario_document) {
  try {
    return read_problem(document, file, scenario_document);
  } catch (const Refusal& r) {
    throw FalsificationProblemError(file.string(), r.path, r.reason);
  } catch (const InputError& e) {  // the base scenario's file
    throw FalsificationProblemError(file.string(), "scenario", e.what());
  }
}

FalsificationProblem read_falsification_problem(const std::filesystem::path& file) {
  std::string text;
  try {
    text = read_regular_file(file, kMaxInputFileBytes, "falsification problem");
  } catch (const InputError& e) {
    throw FalsificationProblemError(file.string(), "", e.what());
  }
  json document;
  try {
    document = parse_json(text, "the text", kMaxProblemDepth);
  } catch (const JsonError& e) {
    throw FalsificationProblemError(file.string(), e.dotted_path(),
                                    fmt::format("not valid JSON: {}", e.reason()));
  }
  return falsification_problem_from_json(document, file);
}

std::vector<FalsificationProblem> read_falsification_problems(const std::filesystem::path& folder) {
  std::vector<std::filesystem::path> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    if (entry.path().extension() == ".json") files.push_back(entry.path());
  }
  if (error) {
    throw InputError(fmt::format("falsification problems: cannot list {}: {}",
                                 quoted_excerpt(folder.string(), kMaxQuotedPathChars),
                                 error.message()));
  }
  std::sort(files.begin(), files.end());
  std::vector<FalsificationProblem> problems;
  for (const auto& f : files) problems.push_back(read_falsification_problem(f));
  return problems;
}

Scenario scenario_of_input(const FalsificationProblem& problem, const std::vector<double>& input) {
  if (input.size() != problem.inputs.size()) {
    throw InputError(fmt::format("falsification problem {}: an input of {} values for {} inputs",
                                 quoted_excerpt(problem.name), input.size(),
                                 problem.inputs.size()));
  }
  json document = *problem.scenario_document;
  for (std::size_t i = 0; i < input.size(); ++i) {
    const InputParameter& p = problem.inputs[i];
    if (!(input[i] >= p.min && input[i] <= p.max)) {
      throw InputError(fmt::format("falsification problem {}: input {} = {} is outside [{}, {}]",
                                   quoted_excerpt(problem.name), p.name, input[i], p.min, p.max));
    }
    if (p.kind == InputKind::scenario_number) {
      try {
        slot_at(document, p.target, p.name) = input[i];
      } catch (const Refusal& r) {
        throw InputError(r.path + ": " + r.reason);
      }
    }
  }
  Scenario s = scenario_from_json(document, problem.scenario_file);
  apply_coefficient_errors(problem, input, s);
  apply_initial_offsets(problem, input, s);
  apply_gusts(problem, input, s);
  return s;
}

bool command_is_fixed(const FalsificationProblem& problem) {
  return std::none_of(problem.inputs.begin(), problem.inputs.end(), [](const InputParameter& p) {
    return p.kind == InputKind::scenario_number &&
           (p.target.starts_with("command.") || p.target.starts_with("design_aircraft") ||
            p.target == "duration_s");
  });
}

std::vector<std::string> limit_paths(const Specification& spec) {
  std::vector<std::string> paths;
  if (spec.max_total_error_m) paths.push_back("max_total_error_m");
  if (spec.settled_error) paths.push_back("settled_error.max_total_error_m");
  const std::pair<const char*, const std::optional<RangeLimit>*> ranges[] = {
      {"angle_of_attack_deg", &spec.angle_of_attack_deg},
      {"normal_load_factor_g", &spec.normal_load_factor_g},
      {"pitch_deg", &spec.pitch_deg},
      {"thrust_to_weight", &spec.thrust_to_weight},
      {"elevator_deg", &spec.elevator_deg},
      {"elevator_rate_degps", &spec.elevator_rate_degps},
      {"height_above_ground_m", &spec.height_above_ground_m}};
  for (const auto& [name, range] : ranges) {
    if (!range->has_value()) continue;
    if ((*range)->min) paths.push_back(std::string(name) + ".min");
    if ((*range)->max) paths.push_back(std::string(name) + ".max");
  }
  return paths;
}

double requirement_robustness(const FalsificationProblem& problem,
                              const SpecificationEvaluation& evaluation) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const LimitMargin& m : evaluation.margins) {
    const bool kept =
        problem.limits.empty() ||
        std::find(problem.limits.begin(), problem.limits.end(), m.limit) != problem.limits.end();
    if (kept && !std::isnan(m.relative_margin)) smallest = std::min(smallest, m.relative_margin);
  }
  if (is_failure_class(evaluation.verdict)) return std::min(-1.0, smallest);
  return smallest;
}

const char* to_string(InputKind kind) {
  switch (kind) {
    case InputKind::scenario_number:
      return "scenario_number";
    case InputKind::initial_offset:
      return "initial_offset";
    case InputKind::coefficient_error:
      return "coefficient_error";
    case InputKind::gust_u:
      return "gust_u";
    case InputKind::gust_w:
      return "gust_w";
  }
  return "scenario_number";
}

json to_json(const InputParameter& p) {
  json j = {{"name", p.name}, {"kind", to_string(p.kind)}, {"min", p.min}, {"max", p.max}};
  if (!p.target.empty()) j["target"] = p.target;
  if (p.kind == InputKind::gust_u || p.kind == InputKind::gust_w) j["point"] = p.point;
  return j;
}

}  // namespace ctol
