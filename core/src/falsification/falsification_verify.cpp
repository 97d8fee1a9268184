#include "ctol/falsification/falsification_verify.hpp"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsification_campaign.hpp"
#include "ctol/foundation/input_text.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/run.hpp"

namespace ctol {

namespace {

using nlohmann::json;

const std::vector<std::string> kColumns = {
    "system",          "property", "simulations", "time",      "falsified",
    "robustness",      "input",    "controller",  "falsifier", "seed",
    "best_robustness", "verdict",  "worst_limit"};

enum Column {
  property = 1,
  simulations = 2,
  falsified = 4,
  robustness = 5,
  input = 6,
  controller = 7,
  falsifier = 8,
  seed = 9,
  best_robustness = 10
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(line.substr(start, comma == std::string::npos ? comma : comma - start));
    if (comma == std::string::npos) return cells;
    start = comma + 1;
  }
}

std::optional<double> number_of(const std::string& text) {
  if (text == "inf") return std::numeric_limits<double>::infinity();
  if (text == "-inf") return -std::numeric_limits<double>::infinity();
  double x = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return x;
}

std::optional<std::uint64_t> count_of(const std::string& text) {
  std::uint64_t x = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), x);
  if (error != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
  return x;
}

// A row that passed the checks that need no flight, to be re-flown.
struct Reflight {
  std::size_t line = 0;
  std::shared_ptr<const FalsificationProblem> problem{};
  std::string controller{};
  std::vector<double> input{};
  double robustness = 0.0;
  bool falsified = false;
};

class RowChecker {
 public:
  RowChecker(const FalsificationCampaign& campaign, FalsificationVerification& out)
      : campaign_(campaign), out_(out) {}

  std::optional<Reflight> check(std::size_t line, const std::vector<std::string>& cells) {
    line_ = line;
    ok_ = true;
    if (cells.size() != kColumns.size()) {
      reject("row", fmt::format("{} cells, not {}", cells.size(), kColumns.size()));
      return std::nullopt;
    }
    Reflight r{.line = line};
    r.problem = campaign_.problem_named(cells[property]);
    if (!r.problem)
      reject("property", "no problem of the campaign is named " + quoted_excerpt(cells[property]));
    r.controller = cells[controller];
    known(campaign_.controllers(), cells[controller], "controller");
    known(campaign_.falsifiers(), cells[falsifier], "falsifier");
    check_seed(cells[seed]);
    check_simulations(cells[simulations]);
    const auto rob = number_of(cells[robustness]);
    const auto best = number_of(cells[best_robustness]);
    if (!rob) reject("robustness", "not a number");
    if (!best) reject("best_robustness", "not a number");
    if (rob && best && *best > *rob) reject("best_robustness", "above the reported robustness");
    if (cells[falsified] != "0" && cells[falsified] != "1") reject("falsified", "neither 0 nor 1");
    r.falsified = cells[falsified] == "1";
    if (rob) {
      r.robustness = *rob;
      if (r.falsified != (*rob < 0.0)) {
        reject("falsified", fmt::format("{} with a robustness of {}", cells[falsified], *rob));
      }
    }
    if (r.problem) check_input(cells[input], *r.problem, r.input);
    return ok_ ? std::optional<Reflight>(std::move(r)) : std::nullopt;
  }

 private:
  void reject(const std::string& field, const std::string& reason) {
    out_.disagreements.push_back({line_, field, reason});
    ok_ = false;
  }
  void known(const std::vector<std::string>& names, const std::string& name, const char* field) {
    if (std::find(names.begin(), names.end(), name) == names.end()) {
      reject(field, fmt::format("{} is not one of the campaign's", quoted_excerpt(name)));
    }
  }
  void check_seed(const std::string& text) {
    const auto s = count_of(text);
    if (!s || *s < campaign_.first_seed() ||
        *s - campaign_.first_seed() >= campaign_.repetitions()) {
      reject("seed", quoted_excerpt(text) + " is not a seed of the campaign");
    }
  }
  void check_simulations(const std::string& text) {
    const auto n = count_of(text);
    if (!n || *n == 0) {
      reject("simulations", quoted_excerpt(text) + " is not a count of at least 1");
    } else if (*n > campaign_.budget()) {
      reject("simulations", fmt::format("{} is over the budget of {}", *n, campaign_.budget()));
    }
  }
  void check_input(const std::string& text, const FalsificationProblem& problem,
                   std::vector<double>& values) {
    try {
      values = input_from_text(text);
    } catch (const InputError& e) {
      reject("input", e.what());
      return;
    }
    if (values.size() != problem.inputs.size()) {
      reject("input", fmt::format("{} values for {} inputs", values.size(), problem.inputs.size()));
      return;
    }
    for (std::size_t i = 0; i < values.size(); ++i) {
      const InputParameter& p = problem.inputs[i];
      if (!(values[i] >= p.min && values[i] <= p.max)) {
        reject("input",
               fmt::format("{} = {} is outside [{}, {}]", p.name, values[i], p.min, p.max));
      }
    }
  }

  const FalsificationCampaign& campaign_;
  FalsificationVerification& out_;
  std::size_t line_ = 0;
  bool ok_ = true;
};

// Re-flies every row on `threads` threads; a disagreement per row whose robustness differs.
void refly(const std::vector<Reflight>& rows, unsigned threads, FalsificationVerification& out) {
  // One objective per problem x controller (its inversion, when the command is fixed, once).
  std::map<std::pair<std::string, std::string>, std::unique_ptr<FalsificationObjective>> objectives;
  for (const Reflight& r : rows) {
    auto& slot = objectives[{r.problem->name, r.controller}];
    if (!slot) {
      slot =
          std::make_unique<FalsificationObjective>(r.problem, registered_controller(r.controller));
    }
  }
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  auto work = [&] {
    for (std::size_t i = next++; i < rows.size(); i = next++) {
      const Reflight& r = rows[i];
      const double again = objectives.at({r.problem->name, r.controller})->robustness(r.input);
      const bool same = again == r.robustness ||
                        std::fabs(again - r.robustness) <= r.problem->robustness_tolerance;
      std::lock_guard lock(mutex);
      ++out.reflown;
      if (!same || (again < 0.0) != r.falsified) {
        out.disagreements.push_back(
            {r.line, "robustness",
             fmt::format("recorded {:.17g}, re-flown {:.17g} (tolerance {:g})", r.robustness, again,
                         r.problem->robustness_tolerance)});
      }
    }
  };
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads =
      static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(rows.size(), 1)));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (auto& t : pool) t.join();
}

}  // namespace

FalsificationVerification verify_falsification_results(const std::filesystem::path& results_csv,
                                                       unsigned threads) {
  const json metrics = read_json(results_csv.parent_path() / "metrics.json");
  const bool campaign_metrics = metrics.is_object() && metrics.contains("sweep") &&
                                metrics["sweep"].is_object() &&
                                metrics["sweep"].value("study", std::string()) == "falsification" &&
                                metrics.contains("settings");
  if (!campaign_metrics) {
    throw InputError(fmt::format("{}: the metrics.json beside it is not a falsification campaign's",
                                 quoted_excerpt(results_csv.string(), kMaxQuotedPathChars)));
  }
  const auto campaign = FalsificationCampaign::from_settings(metrics["settings"]);
  std::istringstream text(read_regular_file(results_csv, kMaxJsonFileBytes, "results file"));
  std::string line;
  if (!std::getline(text, line) || split(line) != kColumns) {
    throw InputError(fmt::format("{}: the first line is not results.csv's header",
                                 quoted_excerpt(results_csv.string(), kMaxQuotedPathChars)));
  }
  FalsificationVerification out;
  RowChecker checker(*campaign, out);
  std::vector<Reflight> reflights;
  for (std::size_t number = 2; std::getline(text, line); ++number) {
    ++out.rows;
    if (auto r = checker.check(number, split(line))) {
      out.falsifying += r->falsified ? 1 : 0;
      reflights.push_back(std::move(*r));
    }
  }
  refly(reflights, threads, out);
  std::sort(out.disagreements.begin(), out.disagreements.end(),
            [](const RowDisagreement& a, const RowDisagreement& b) { return a.line < b.line; });
  return out;
}

}  // namespace ctol
