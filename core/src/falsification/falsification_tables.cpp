// The campaign's files, made from its rows alone: results.csv, summary.csv, table.md,
// convergence.csv and grid.csv.
#include <algorithm>
#include <cmath>
#include <limits>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/falsification/falsification_campaign.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/sweep/sweep_case.hpp"

namespace ctol {

namespace {

using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A number of a CSV cell: empty when not known, +/-inf as such, else to 17 digits.
std::string cell(double x) {
  if (std::isnan(x)) return "";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{:.17g}", x);
}

std::string short_number(double x) {
  if (std::isnan(x)) return "-";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  return fmt::format("{:.4g}", x);
}

double median(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double x) { return std::isnan(x); }),
               values.end());
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const std::size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// What summary.csv and table.md say of one problem x controller x falsifier.
struct Group {
  std::string property{}, controller{}, falsifier{};
  std::size_t repetitions = 0, falsified = 0, simulations = 0;
  std::vector<double> to_falsify{};  // simulations to the first falsifying input
  std::vector<double> best{};        // best robustness of each repetition
  std::vector<std::vector<double>> best_so_far{};
  double cpu_s = 0.0;
};

double rate(const Group& g) {
  return g.repetitions ? static_cast<double>(g.falsified) / static_cast<double>(g.repetitions)
                       : kNaN;
}

bool is_search(const json& row) {
  return row.value("kind", std::string()) == "search";
}

std::vector<Group> groups_of(const FalsificationCampaign& campaign, const std::vector<json>& rows) {
  std::vector<Group> groups;
  for (const auto& p : campaign.problems()) {
    for (const auto& c : campaign.controllers()) {
      for (const auto& f : campaign.falsifiers()) groups.push_back({p->name, c, f});
    }
  }
  for (const json& row : rows) {
    if (!is_search(row)) continue;
    auto g = std::find_if(groups.begin(), groups.end(), [&](const Group& x) {
      return x.property == row["property"] && x.controller == row["controller"] &&
             x.falsifier == row["falsifier"];
    });
    if (g == groups.end())
      throw InputError("falsification: a row of no problem x controller x falsifier");
    ++g->repetitions;
    const auto simulations = row["simulations"].get<std::size_t>();
    g->simulations += simulations;
    if (row["falsified"].get<bool>()) {
      ++g->falsified;
      g->to_falsify.push_back(static_cast<double>(simulations));
    }
    g->best.push_back(number_at(row, "best_robustness"));
    g->cpu_s += number_at(row, "time_s");
    std::vector<double> trace;
    double best = std::numeric_limits<double>::infinity();
    for (const json& r : row["trace"]) {
      best = std::min(best, r.is_null() ? best : r.get<double>());
      trace.push_back(best);
    }
    g->best_so_far.push_back(std::move(trace));
  }
  return groups;
}

double stat(const std::vector<double>& v, const char* which) {
  if (v.empty()) return kNaN;
  if (std::string(which) == "min") return *std::min_element(v.begin(), v.end());
  if (std::string(which) == "max") return *std::max_element(v.begin(), v.end());
  if (std::string(which) == "median") return median(v);
  double sum = 0.0;
  for (double x : v) sum += x;
  return sum / static_cast<double>(v.size());
}

std::string summary_csv(const std::vector<Group>& groups) {
  std::string text =
      "property,controller,falsifier,repetitions,falsified,falsification_rate,"
      "mean_simulations,median_simulations,min_simulations,max_simulations,"
      "median_best_robustness,cpu_s,simulations_per_s\n";
  for (const Group& g : groups) {
    text += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", g.property, g.controller,
                        g.falsifier, g.repetitions, g.falsified, cell(rate(g)),
                        cell(stat(g.to_falsify, "mean")), cell(stat(g.to_falsify, "median")),
                        cell(stat(g.to_falsify, "min")), cell(stat(g.to_falsify, "max")),
                        cell(median(g.best)), cell(g.cpu_s),
                        cell(g.cpu_s > 0 ? static_cast<double>(g.simulations) / g.cpu_s : kNaN));
  }
  return text;
}

// Best robustness after k simulations, k = 1 .. budget: median and range over the repetitions
// (a repetition that stopped keeps its last best).
std::string convergence_csv(const std::vector<Group>& groups, std::size_t budget) {
  std::string text = "property,controller,falsifier,simulation,median,min,max\n";
  for (const Group& g : groups) {
    if (g.best_so_far.empty()) continue;
    for (std::size_t k = 0; k < budget; ++k) {
      std::vector<double> at;
      for (const auto& trace : g.best_so_far) {
        if (!trace.empty()) at.push_back(trace[std::min(k, trace.size() - 1)]);
      }
      text += fmt::format("{},{},{},{},{},{},{}\n", g.property, g.controller, g.falsifier, k + 1,
                          cell(median(at)), cell(stat(at, "min")), cell(stat(at, "max")));
    }
  }
  return text;
}

// The lowest robustness of each problem x controller's grid, or NaN without one.
double grid_lowest(const std::vector<json>& rows, const std::string& property,
                   const std::string& controller) {
  double lowest = kNaN;
  for (const json& row : rows) {
    if (row.value("kind", std::string()) != "grid" || row["property"] != property ||
        row["controller"] != controller) {
      continue;
    }
    const double r = number_at(row, "robustness");
    if (std::isnan(lowest) || r < lowest) lowest = r;
  }
  return lowest;
}

std::string markdown(const std::vector<Group>& groups, const std::vector<json>& rows) {
  std::string text =
      "| problem | controller | falsifier | falsified | median simulations | mean | min-max | "
      "median best robustness | lowest robustness | grid's lowest |\n"
      "|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  for (const Group& g : groups) {
    const std::string range = g.to_falsify.empty() ? "-"
                                                   : fmt::format("{}-{}", stat(g.to_falsify, "min"),
                                                                 stat(g.to_falsify, "max"));
    text += fmt::format("| {} | {} | {} | {}/{} | {} | {} | {} | {} | {} | {} |\n", g.property,
                        g.controller, g.falsifier, g.falsified, g.repetitions,
                        short_number(stat(g.to_falsify, "median")),
                        short_number(stat(g.to_falsify, "mean")), range,
                        short_number(median(g.best)), short_number(stat(g.best, "min")),
                        short_number(grid_lowest(rows, g.property, g.controller)));
  }
  return text;
}

std::string grid_csv(const std::vector<json>& rows) {
  std::string text = "property,controller,input,robustness,verdict,worst_limit\n";
  for (const json& row : rows) {
    if (row.value("kind", std::string()) != "grid") continue;
    text += fmt::format("{},{},{},{},{},{}\n", row["property"].get<std::string>(),
                        row["controller"].get<std::string>(),
                        input_text(row["input"].get<std::vector<double>>()),
                        cell(number_at(row, "robustness")), row["verdict"].get<std::string>(),
                        row["worst_limit"].get<std::string>());
  }
  return text;
}

}  // namespace

std::string FalsificationCampaign::table(const std::vector<json>& rows) const {
  std::string text =
      "system,property,simulations,time,falsified,robustness,input,controller,falsifier,seed,"
      "best_robustness,verdict,worst_limit\n";
  for (const json& row : rows) {
    if (!is_search(row)) continue;
    text += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                        row["system"].get<std::string>(), row["property"].get<std::string>(),
                        row["simulations"].get<std::size_t>(), cell(number_at(row, "time_s")),
                        row["falsified"].get<bool>() ? 1 : 0, cell(number_at(row, "robustness")),
                        input_text(row["input"].get<std::vector<double>>()),
                        row["controller"].get<std::string>(), row["falsifier"].get<std::string>(),
                        row["seed"].get<std::uint64_t>(), cell(number_at(row, "best_robustness")),
                        row["verdict"].get<std::string>(), row["worst_limit"].get<std::string>());
  }
  return text;
}

json FalsificationCampaign::summary(const std::vector<json>& rows) const {
  json groups = json::array();
  for (const Group& g : groups_of(*this, rows)) {
    groups.push_back(
        {{"property", g.property},
         {"controller", g.controller},
         {"falsifier", g.falsifier},
         {"repetitions", g.repetitions},
         {"falsified", g.falsified},
         {"falsification_rate", number_or_null(rate(g))},
         {"median_simulations", number_or_null(stat(g.to_falsify, "median"))},
         {"mean_simulations", number_or_null(stat(g.to_falsify, "mean"))},
         {"median_best_robustness", number_or_null(median(g.best))},
         {"grid_lowest_robustness", number_or_null(grid_lowest(rows, g.property, g.controller))}});
  }
  return {{"groups", groups}, {"budget", budget_}, {"repetitions", repetitions_}};
}

std::vector<std::pair<std::string, std::string>> FalsificationCampaign::extra_files(
    const std::vector<json>& rows) const {
  const std::vector<Group> groups = groups_of(*this, rows);
  return {{"summary.csv", summary_csv(groups)},
          {"table.md", markdown(groups, rows)},
          {"convergence.csv", convergence_csv(groups, budget_)},
          {"grid.csv", grid_csv(rows)}};
}

}  // namespace ctol
