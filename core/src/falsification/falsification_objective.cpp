#include "ctol/falsification/falsification_objective.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "ctol/results/results_io.hpp"

namespace ctol {

FalsificationObjective::FalsificationObjective(std::shared_ptr<const FalsificationProblem> problem,
                                               RunController controller)
    : problem_(std::move(problem)), controller_(std::move(controller)) {
  if (command_is_fixed(*problem_)) {
    std::vector<double> lowest;
    for (const InputParameter& p : problem_->inputs) lowest.push_back(p.min);
    fixed_feedforward_ = std::make_shared<const ScenarioFeedforward>(
        scenario_feedforward(scenario_of_input(*problem_, lowest)));
  }
}

InputOutcome FalsificationObjective::fly(const std::vector<double>& input) const {
  Scenario scenario = scenario_of_input(*problem_, input);
  const Specification specification = run_specification(scenario);
  // Per input, a controller that feeds forward computes the inversion in its design.
  const ScenarioFeedforward feedforward =
      fixed_feedforward_ ? *fixed_feedforward_ : ScenarioFeedforward{};
  const Run run = make_run(std::move(scenario), controller_);
  const Flight flight = ctol::fly(run, specification, feedforward);
  InputOutcome outcome;
  outcome.robustness = requirement_robustness(*problem_, flight.evaluation);
  outcome.verdict = flight.evaluation.verdict;
  outcome.message = flight.evaluation.message;
  double smallest = std::numeric_limits<double>::infinity();
  for (const LimitMargin& m : flight.evaluation.margins) {
    const bool kept = problem_->limits.empty() ||
                      std::find(problem_->limits.begin(), problem_->limits.end(), m.limit) !=
                          problem_->limits.end();
    if (kept && m.relative_margin < smallest) {
      smallest = m.relative_margin;
      outcome.worst_limit = m.limit;
      outcome.worst_time_s = m.worst_time_s;
    }
  }
  return outcome;
}

nlohmann::json to_json(const InputOutcome& o) {
  return {{"robustness", number_or_null(o.robustness)},
          {"verdict", to_string(o.verdict)},
          {"worst_limit", o.worst_limit},
          {"worst_time_s", number_or_null(o.worst_time_s)},
          {"message", o.message}};
}

}  // namespace ctol
