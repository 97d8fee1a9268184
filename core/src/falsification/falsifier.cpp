// The search session and the falsifier registry's entry point. A robustness that is NaN (a
// requirement that cannot be evaluated) is recorded and returned as +infinity: it falsifies
// nothing, and a search ranks it as the worst value rather than comparing with NaN.
#include "ctol/falsification/falsifier.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

void check_box(const std::vector<double>& lower, const std::vector<double>& upper) {
  if (lower.size() != upper.size()) {
    throw InputError(
        fmt::format("search box: {} lower bounds but {} upper bounds", lower.size(), upper.size()));
  }
  if (lower.empty()) throw InputError("search box: no coordinate");
  for (std::size_t i = 0; i < lower.size(); ++i) {
    if (!std::isfinite(lower[i]) || !std::isfinite(upper[i])) {
      throw InputError(
          fmt::format("search box: coordinate {} has a bound that is not finite "
                      "([{}, {}])",
                      i, lower[i], upper[i]));
    }
    if (lower[i] > upper[i]) {
      throw InputError(
          fmt::format("search box: coordinate {} has lower bound {} above upper "
                      "bound {}",
                      i, lower[i], upper[i]));
    }
  }
}

void check_length(const char* what, std::size_t given, std::size_t dimension) {
  if (given != dimension) {
    throw InputError(fmt::format("search session: {} of {} coordinates for a box of {}", what,
                                 given, dimension));
  }
}

}  // namespace

SearchSession::SearchSession(std::vector<double> lower, std::vector<double> upper,
                             std::size_t budget, Robustness robustness)
    : lower_(std::move(lower)),
      upper_(std::move(upper)),
      budget_(budget),
      robustness_(std::move(robustness)) {
  check_box(lower_, upper_);
  if (budget_ < 1) throw InputError("search session: the budget must be at least 1 simulation");
  if (!robustness_) throw InputError("search session: no robustness function");
}

double SearchSession::simulate(const std::vector<double>& input) {
  if (done()) return std::numeric_limits<double>::infinity();
  check_length("an input", input.size(), dimension());
  std::vector<double> clamped(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) {
    if (std::isnan(input[i])) {
      throw InputError(fmt::format("search session: input coordinate {} is NaN", i));
    }
    clamped[i] = std::clamp(input[i], lower_[i], upper_[i]);
  }
  double r = robustness_(clamped);
  if (std::isnan(r)) r = std::numeric_limits<double>::infinity();
  samples_.push_back({std::move(clamped), r});
  if (r < 0.0) falsified_ = true;
  return r;
}

std::vector<double> SearchSession::from_unit(const std::vector<double>& unit_point) const {
  check_length("a unit point", unit_point.size(), dimension());
  std::vector<double> input(unit_point.size());
  for (std::size_t i = 0; i < unit_point.size(); ++i) {
    input[i] = lower_[i] + unit_point[i] * (upper_[i] - lower_[i]);
  }
  return input;
}

double SearchSession::simulate_unit(const std::vector<double>& unit_point) {
  if (done()) return std::numeric_limits<double>::infinity();
  return simulate(from_unit(unit_point));
}

const FalsificationSample& SearchSession::best() const {
  if (samples_.empty()) throw Error("search session: no sample yet, so no best one");
  // min_element keeps the first of equal values.
  return *std::min_element(samples_.begin(), samples_.end(),
                           [](const FalsificationSample& a, const FalsificationSample& b) {
                             return a.robustness < b.robustness;
                           });
}

void run_falsifier(const std::string& name, SearchSession& session, std::uint64_t seed) {
  const FalsifierType& entry = FalsifierRegistry::instance().find(name);
  const nlohmann::json parameters =
      checked_parameters(nlohmann::json::object(), entry.parameters, name + ".parameters");
  entry.search(session, parameters, seed);
  // Every falsifier spends its budget unless it falsifies: a report compares them so.
  if (!session.done()) {
    throw Error(
        fmt::format("falsifier {} stopped after {} of {} simulations without a negative "
                    "robustness",
                    name, session.samples().size(), session.budget()));
  }
}

std::vector<double> uniform_unit_point(CaseRandom& random, std::size_t dimension) {
  std::vector<double> point(dimension);
  for (double& u : point) u = random.uniform();
  return point;
}

}  // namespace ctol
