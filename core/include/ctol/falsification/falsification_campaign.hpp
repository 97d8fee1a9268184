// Falsification runs and the campaign of them (docs/falsification.md). One run: a falsifier
// searching one problem for one controller from one seed, within a budget of simulations. The
// campaign: every problem x controller x falsifier x repetition (and each problem's brute-force
// grid) as a sweep study, so that it runs on the threads, shards, restart file, MPI ranks and
// progress line of every study. Its files are made from the rows alone: results.csv (one row
// per repetition, ARCH-COMP's columns first), summary.csv, table.md, convergence.csv (best
// robustness against simulations) and grid.csv.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/falsification/falsification_objective.hpp"
#include "ctol/falsification/falsifier.hpp"
#include "ctol/sweep/sweep.hpp"

namespace ctol {

struct FalsificationRun {
  std::string property;  // the problem's name
  std::string controller;
  std::string falsifier;
  std::uint64_t seed = 0;
  std::size_t budget = 0;
  std::vector<FalsificationSample> samples;  // every simulation, in order
  bool falsified = false;
  // The input reported: the first with a negative robustness, else the one with the smallest;
  // its outcome. Its robustness is the smallest of the run (a run stops at the first negative).
  std::vector<double> input;
  InputOutcome outcome;
  double cpu_time_s = 0.0;  // this thread's, for the whole search
};

// The registered falsifier `falsifier` searching `objective` with `budget` simulations from
// `seed`. InputError for an unknown falsifier or a budget of 0.
FalsificationRun falsify(const FalsificationObjective& objective, const std::string& falsifier,
                         std::size_t budget, std::uint64_t seed);

// The row of a run (what rows.jsonl and Python give): {"system", "property", "controller",
// "falsifier", "seed", "budget", "simulations", "time_s", "falsified", "robustness",
// "best_robustness", "input", "input_names", "verdict", "worst_limit", "worst_time_s",
// "message", "trace"} (trace: the robustness of every simulation).
nlohmann::json to_json(const FalsificationRun& run, const FalsificationProblem& problem);

// The controllers of the default campaign: every registered one but those whose single run costs
// far more than the others' (the preview controller re-solves the inversion along the run).
std::vector<std::string> default_campaign_controllers();
// What a campaign runs.
struct CampaignSettings {
  std::vector<std::filesystem::path> problem_files;
  std::vector<std::string> controllers;  // registered names
  std::vector<std::string> falsifiers;   // registered names
  std::size_t repetitions = 10;          // seeds first_seed .. first_seed + repetitions - 1
  std::uint64_t first_seed = 0;
  std::size_t budget = 300;
  bool grids = true;  // each problem's brute-force grid (problem.grid) beside the falsifiers
};

class FalsificationCampaign final : public SweepStudy {
 public:
  // Reads and checks every problem file and name first (InputError naming the first that is
  // refused).
  explicit FalsificationCampaign(const CampaignSettings& settings);
  // The campaign that metrics.json's settings record (the problems as they were read then):
  // for a merge, and for the validator that re-flies its rows. InputError naming the field.
  static std::unique_ptr<FalsificationCampaign> from_settings(const nlohmann::json& settings);

  std::string name() const override { return "falsification"; }
  nlohmann::json settings() const override;
  std::size_t case_count() const override { return cases_.size(); }
  nlohmann::json compute_row(std::size_t index) const override;
  std::string table_file() const override { return "results.csv"; }
  std::string table(const std::vector<nlohmann::json>& rows) const override;
  nlohmann::json summary(const std::vector<nlohmann::json>& rows) const override;
  std::vector<std::pair<std::string, std::string>> extra_files(
      const std::vector<nlohmann::json>& rows) const override;

  const std::vector<std::shared_ptr<const FalsificationProblem>>& problems() const {
    return problems_;
  }
  const std::vector<std::string>& controllers() const { return controllers_; }
  const std::vector<std::string>& falsifiers() const { return falsifiers_; }
  std::size_t budget() const { return budget_; }
  std::size_t repetitions() const { return repetitions_; }
  std::uint64_t first_seed() const { return first_seed_; }
  // The problem named `name`, or null.
  std::shared_ptr<const FalsificationProblem> problem_named(const std::string& name) const;

 private:
  struct Case {
    std::size_t problem = 0, controller = 0, falsifier = 0, repetition = 0;
    bool grid = false;
    std::vector<double> grid_input{};  // grid cases: the cell's input
  };
  class ObjectiveCache;  // the objective of each problem x controller, built by its first case
  FalsificationCampaign();
  void make_cases();

  std::vector<std::shared_ptr<const FalsificationProblem>> problems_;
  std::vector<std::string> controllers_, falsifiers_;
  std::size_t repetitions_ = 10;
  std::uint64_t first_seed_ = 0;
  std::size_t budget_ = 300;
  bool grids_ = true;
  std::vector<Case> cases_;
  std::shared_ptr<ObjectiveCache> objectives_;
};

// The points of a problem's brute-force grid (problem.grid points per input, evenly spaced from
// min to max), first input slowest.
std::vector<std::vector<double>> grid_inputs(const FalsificationProblem& problem);

// An input as results.csv writes it, "[v1 v2 ...]" (every value to 17 digits, so that it reads
// back exactly), and read back (InputError for any other text).
std::string input_text(const std::vector<double>& input);
std::vector<double> input_from_text(const std::string& text);

}  // namespace ctol
