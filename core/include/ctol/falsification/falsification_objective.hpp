// What a falsifier minimises: one input of a problem flown by one controller and judged by the
// problem's requirement. The stable inversion along the command is computed once when no input
// changes the command (command_is_fixed), and for every input otherwise.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/falsification/falsification_problem.hpp"
#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"

namespace ctol {

// One input flown: its robustness, the verdict of the whole specification and the limit with
// the smallest relative margin among the requirement's.
struct InputOutcome {
  double robustness = 0.0;
  Verdict verdict = Verdict::pass;
  std::string worst_limit;  // empty when no limit has a margin (a run that never started)
  double worst_time_s = 0.0;
  std::string message;  // the run's failure, or empty
};

class FalsificationObjective {
 public:
  // `controller` as a run takes it (registered_controller, or a factory of outside code).
  FalsificationObjective(std::shared_ptr<const FalsificationProblem> problem,
                         RunController controller);

  // Thread-safe: flies `input` (InputError when it is not an input of the problem).
  InputOutcome fly(const std::vector<double>& input) const;
  double robustness(const std::vector<double>& input) const { return fly(input).robustness; }

  const FalsificationProblem& problem() const { return *problem_; }
  const std::string& controller_name() const { return controller_.name; }

 private:
  std::shared_ptr<const FalsificationProblem> problem_;
  RunController controller_;
  std::shared_ptr<const ScenarioFeedforward> fixed_feedforward_;  // null: per input
};

nlohmann::json to_json(const InputOutcome& outcome);

}  // namespace ctol
