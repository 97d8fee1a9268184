// `make check`: every reproduced number against the published one
// (paper_figures/paper_values.json). Prints one table, writes results/check.json, exits 1 when a
// required quantity fails.
#include <cmath>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "experiment_common.hpp"

namespace {

using nlohmann::json;

double lookup(const std::filesystem::path& results, const json& spec,
              std::map<std::string, json>& cache) {
  const std::string file = spec.at("file").get<std::string>();
  if (!cache.contains(file))
    cache[file] = ctol::without_provenance(ctol::read_json(results / file));
  const json::json_pointer pointer(spec.at("pointer").get<std::string>());
  if (!cache[file].contains(pointer) || !cache[file][pointer].is_number()) {
    throw ctol::Error(fmt::format("check: {} has no number at {}", file, pointer.to_string()));
  }
  double value = cache[file][pointer].get<double>();
  if (spec.value("abs", false)) value = std::abs(value);
  if (spec.value("negate", false)) value = -value;
  if (spec.contains("divide_by")) value /= lookup(results, spec["divide_by"], cache);
  return value;
}

bool passes(const std::string& comparison, double paper, double suite, double tolerance) {
  if (comparison == "relative") return std::abs(suite - paper) <= tolerance * std::abs(paper);
  if (comparison == "absolute") return std::abs(suite - paper) <= tolerance;
  if (comparison == "sign") return (suite < 0) == (paper < 0) && suite != 0.0;
  if (comparison == "at_least") return suite >= tolerance;
  throw ctol::InputError(fmt::format("check: unknown comparison '{}'", comparison));
}

std::string describe_tolerance(const std::string& comparison, double tolerance) {
  if (comparison == "relative") return fmt::format("{:g} %", 100 * tolerance);
  if (comparison == "absolute") return fmt::format("+-{:g}", tolerance);
  if (comparison == "sign") return "same sign";
  return fmt::format(">= {:g}", tolerance);
}

// Does `found` say what `expected` says? Objects list only the keys they check, arrays must
// match in length, numbers to `tolerance` relative, everything else exactly. Each difference
// is appended to `mismatches` as one line naming the file and the JSON pointer.
void compare_setting(const json& found, const json& expected, const std::string& where,
                     double tolerance, std::vector<std::string>& mismatches) {
  if (expected.is_object()) {
    if (!found.is_object()) {
      mismatches.push_back(fmt::format("{}: {}, expected an object", where, found.dump()));
      return;
    }
    for (const auto& [key, value] : expected.items()) {
      if (!found.contains(key)) {
        mismatches.push_back(fmt::format("{}/{}: missing, expected {}", where, key, value.dump()));
      } else {
        compare_setting(found[key], value, where + "/" + key, tolerance, mismatches);
      }
    }
    return;
  }
  if (expected.is_array() && found.is_array() && found.size() == expected.size()) {
    for (std::size_t i = 0; i < expected.size(); ++i) {
      compare_setting(found[i], expected[i], fmt::format("{}/{}", where, i), tolerance, mismatches);
    }
    return;
  }
  const bool same = expected.is_number() && found.is_number()
                        ? std::abs(found.get<double>() - expected.get<double>()) <=
                              tolerance * std::abs(expected.get<double>())
                        : found == expected;
  if (!same) {
    mismatches.push_back(fmt::format("{}: {}, expected {}", where, found.dump(), expected.dump()));
  }
}

// The settings each results file must say it ran with (paper_values.json "expect").
// `settings` counts the pointers checked, `differing` those with at least one difference.
std::vector<std::string> check_settings(const std::filesystem::path& results, const json& expect,
                                        std::map<std::string, json>& cache, int& settings,
                                        int& differing) {
  const double tolerance = expect.at("relative_tolerance").get<double>();
  std::vector<std::string> mismatches;
  for (const auto& [file, pointers] : expect.at("files").items()) {
    // Provenance (commit, date, command line) is no setting: it never enters a comparison.
    if (!cache.contains(file))
      cache[file] = ctol::without_provenance(ctol::read_json(results / file));
    for (const auto& [pointer, value] : pointers.items()) {
      ++settings;
      const std::size_t before = mismatches.size();
      const json::json_pointer at(pointer);
      if (!cache[file].contains(at)) {
        mismatches.push_back(
            fmt::format("{}{}: missing, expected {}", file, pointer, value.dump()));
      } else {
        compare_setting(cache[file][at], value, file + pointer, tolerance, mismatches);
      }
      if (mismatches.size() > before) ++differing;
    }
  }
  return mismatches;
}

// Every entry has its keys, a reason when it is not required, and a known comparison; the file
// has the "expect" section.
void validate_paper_file(const json& paper, const std::filesystem::path& paper_file) {
  const std::vector<std::string> keys = {"id",         "quantity",  "paper", "where",   "suite",
                                         "comparison", "tolerance", "why",   "required"};
  for (const json& entry : paper.at("entries")) {
    for (const std::string& key : keys) {
      if (!entry.contains(key)) {
        throw ctol::InputError(fmt::format("{}: entry '{}' lacks '{}'", paper_file.string(),
                                           entry.value("id", "?"), key));
      }
    }
    if (!entry["required"].get<bool>() && !entry.contains("known_discrepancy")) {
      throw ctol::InputError(fmt::format("{}: entry '{}' is not required but gives no reason",
                                         paper_file.string(), entry["id"].get<std::string>()));
    }
    passes(entry["comparison"].get<std::string>(), 1.0, 1.0, 1.0);  // known comparison
  }
  if (!paper.contains("expect") || !paper["expect"].contains("files") ||
      !paper["expect"].contains("relative_tolerance")) {
    throw ctol::InputError(
        fmt::format("{}: no \"expect\" section with \"files\" and "
                    "\"relative_tolerance\" (the settings each file must show)",
                    paper_file.string()));
  }
}

struct Tally {
  int required_failures = 0, known = 0, passed = 0;
};

// Compares every entry with the results, prints its row and returns the report.
json compare_entries(const json& paper, const std::filesystem::path& results,
                     std::map<std::string, json>& cache, Tally& tally) {
  json report = json::array();
  fmt::print("{:<28} {:>12} {:>14} {:>12}  {}\n", "quantity", "paper", "suite", "tolerance",
             "result");
  for (const json& entry : paper["entries"]) {
    const std::string comparison = entry["comparison"].get<std::string>();
    const double published = entry["paper"].get<double>();
    const double tolerance = entry["tolerance"].get<double>();
    const double suite = lookup(results, entry["suite"], cache);
    const bool ok = passes(comparison, published, suite, tolerance);
    const bool required = entry["required"].get<bool>();
    std::string verdict = ok ? "pass" : (required ? "FAIL" : "known discrepancy");
    if (ok) ++tally.passed;
    if (!ok && required) ++tally.required_failures;
    if (!ok && !required) ++tally.known;
    fmt::print("{:<28} {:>12.6g} {:>14.6g} {:>12}  {}\n", entry["id"].get<std::string>(), published,
               suite, describe_tolerance(comparison, tolerance), verdict);
    json line = {{"id", entry["id"]},        {"quantity", entry["quantity"]},
                 {"paper", published},       {"suite", suite},
                 {"comparison", comparison}, {"tolerance", tolerance},
                 {"required", required},     {"pass", ok},
                 {"verdict", verdict},       {"where", entry["where"]},
                 {"why", entry["why"]}};
    if (entry.contains("known_discrepancy")) line["known_discrepancy"] = entry["known_discrepancy"];
    report.push_back(line);
  }
  return report;
}

struct CheckOptions {
  std::filesystem::path paper_file =
      std::filesystem::path(CTOL_SOURCE_DIR) / "paper_figures" / "paper_values.json";
  std::filesystem::path results = CTOL_RESULTS_DIR;
  std::filesystem::path out;
  bool smoke = false;
};

void run_check(const CheckOptions& o) {
  const json paper = ctol::read_json(o.paper_file);
  validate_paper_file(paper, o.paper_file);
  if (o.smoke) {
    fmt::print("check: {} entries in {} are well formed\n", paper["entries"].size(),
               o.paper_file.string());
    return;
  }
  std::map<std::string, json> cache;
  int settings = 0, differing = 0;
  const std::vector<std::string> mismatches =
      check_settings(o.results, paper.at("expect"), cache, settings, differing);
  for (const std::string& line : mismatches) {
    fmt::print("setting {}  FAIL: not the paper's setting\n", line);
  }
  Tally tally;
  const json report = compare_entries(paper, o.results, cache, tally);
  tally.required_failures += static_cast<int>(mismatches.size());
  ctol::write_json((o.out.empty() ? o.results : o.out) / "check.json",
                   ctol::with_provenance({{"entries", report},
                                          {"settings_checked", settings},
                                          {"settings_differing", differing},
                                          {"settings_mismatches", mismatches},
                                          {"passed", tally.passed},
                                          {"known_discrepancies", tally.known},
                                          {"required_failures", tally.required_failures}}));
  const std::string file = o.paper_file.filename().string();
  fmt::print("check: {} passed, {} known discrepancies (explained in {}), {} required failures\n",
             tally.passed, tally.known, file, tally.required_failures);
  fmt::print("check: {} of {} settings as the paper ran them ({} \"expect\")\n",
             settings - differing, settings, file);
  if (tally.required_failures > 0) {
    throw ctol::Error(
        fmt::format("{} required failures ({} of them setting values not the paper's)",
                    tally.required_failures, mismatches.size()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Compare every reproduced number with the published one", "check"};
  CheckOptions o;
  app.add_option("--paper", o.paper_file, "published values with tolerances")
      ->capture_default_str();
  app.add_option("--results", o.results, "results folder of the experiments")
      ->capture_default_str();
  app.add_option("--out", o.out, "where check.json goes (default: the results folder)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string { return text.empty() ? "must not be empty" : ""; },
          ""));
  app.add_flag("--smoke", o.smoke, "only validate the published-values file");
  return ctol::experiments::run_experiment(argc, argv, app, [&] { run_check(o); });
}
