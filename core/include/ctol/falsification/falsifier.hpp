// Falsifiers by name: a search of a box for an input whose robustness is negative. Each
// registers itself in its own source file, as controllers do:
//
//   CTOL_REGISTER(FalsifierRegistry, {.name = "random", .summary = "...", .search = search});
//
// A falsifier sees the box and a SearchSession, which flies one input at a time, records every
// simulation and says when to stop: at the first negative robustness or when the budget of
// simulations is spent. Given the same seed, a falsifier makes the same simulations.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/parameters.hpp"
#include "ctol/foundation/registry.hpp"
#include "ctol/sweep/case_random.hpp"

namespace ctol {

// One simulation of a search: the input flown and its robustness.
struct FalsificationSample {
  std::vector<double> input;
  double robustness = std::numeric_limits<double>::infinity();
};

class SearchSession {
 public:
  using Robustness = std::function<double(const std::vector<double>&)>;
  // `lower`, `upper`: the box (the same length, lower <= upper); `budget` >= 1 simulations.
  SearchSession(std::vector<double> lower, std::vector<double> upper, std::size_t budget,
                Robustness robustness);

  std::size_t dimension() const { return lower_.size(); }
  const std::vector<double>& lower() const { return lower_; }
  const std::vector<double>& upper() const { return upper_; }
  std::size_t budget() const { return budget_; }

  // Flies `input` (clamped into the box, which the optimisers may leave by rounding) and
  // records it; its robustness. After done(), +infinity and nothing is flown.
  double simulate(const std::vector<double>& input);
  // The same for a point of the unit cube [0, 1]^n mapped linearly onto the box.
  double simulate_unit(const std::vector<double>& unit_point);
  std::vector<double> from_unit(const std::vector<double>& unit_point) const;

  // A negative robustness was found, or the budget is spent.
  bool done() const { return falsified() || samples_.size() >= budget_; }
  bool falsified() const { return falsified_; }
  const std::vector<FalsificationSample>& samples() const { return samples_; }
  // The sample with the smallest robustness (the first such); samples() must not be empty.
  const FalsificationSample& best() const;

 private:
  std::vector<double> lower_, upper_;
  std::size_t budget_;
  Robustness robustness_;
  std::vector<FalsificationSample> samples_;
  bool falsified_ = false;
};

// A falsifier searches until session.done(); `parameters` are its own, checked against
// FalsifierType::parameters with every default filled in.
using FalsifierSearch = std::function<void(SearchSession& session, const nlohmann::json& parameters,
                                           std::uint64_t seed)>;

struct FalsifierType {
  static constexpr const char* kind = "falsifier";
  std::string name;
  std::string summary;
  ParameterList parameters;
  FalsifierSearch search;
  int rank = 100;  // listing order: the baseline first
};

using FalsifierRegistry = Registry<FalsifierType>;

// Runs the registered falsifier `name` (InputError for an unknown one) with its default
// parameters on `session`, from `seed`.
void run_falsifier(const std::string& name, SearchSession& session, std::uint64_t seed);

// A point uniform in the unit cube [0, 1]^dimension, from `random` (the same on every
// platform): the starts and samples of the falsifiers that draw at random.
std::vector<double> uniform_unit_point(CaseRandom& random, std::size_t dimension);

}  // namespace ctol
