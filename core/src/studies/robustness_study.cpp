#include "ctol/studies/robustness_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "study_common.hpp"

namespace ctol {

using nlohmann::json;

namespace {

void check(const RobustnessSettings& s) {
  if (s.sigmas.empty()) throw InputError("robustness: no sigma given");
  for (const double sigma : s.sigmas) {
    if (!(sigma > 0.0) || !(sigma < 2.0)) {
      throw InputError(fmt::format("robustness: sigma {} must lie in (0, 2)", sigma));
    }
  }
  if (s.samples < 1) throw InputError("robustness: --samples must be at least 1");
  robustness_case_count(s);
  if (!(s.noe.duration_s > 0.0) || !(s.noe.speed_mps > 0.0)) {
    throw InputError("robustness: the NOE needs a positive duration and speed");
  }
  validate(s.limits);
  study_integrator(s.integrator, false);  // a known setting
}

}  // namespace

std::uint64_t robustness_case_count(const RobustnessSettings& s) {
  if (s.samples > kMaxStudyCases ||
      (s.samples > 0 && s.sigmas.size() > (kMaxStudyCases - 1) / s.samples)) {
    throw InputError(
        fmt::format("robustness: {} sigmas x {} samples is more than a study may have "
                    "({} cases)",
                    s.sigmas.size(), s.samples, kMaxStudyCases));
  }
  return 1 + s.sigmas.size() * s.samples;
}

RobustnessSettings robustness_smoke_settings() {
  RobustnessSettings s;
  s.samples = 2;
  return s;
}

json to_json(const RobustnessSettings& s) {
  return {{"sigmas", s.sigmas},
          {"samples_per_sigma", s.samples},
          {"seed", s.seed},
          {"random", "splitmix64 seeded by (seed, case index), Box-Muller normals"},
          {"coefficients", perturbed_coefficient_names()},
          {"noe",
           {{"speed_mps", s.noe.speed_mps},
            {"height_m", s.noe.height_m},
            {"duration_s", s.noe.duration_s},
            {"speed_before_mps", s.noe.speed_before_mps}}},
          {"start", "level trim of the true (perturbed) aircraft"},
          {"limited", s.limited},
          {"aircraft", to_json(s.aircraft)},
          {"actuator_limits", study::limits_to_json(s.limits)},
          {"integrator", s.integrator},
          {"row_format", 1}};
}

RobustnessSettings robustness_settings_from_json(const json& j) {
  try {
    RobustnessSettings s;
    s.sigmas = j.at("sigmas").get<std::vector<double>>();
    s.samples = j.at("samples_per_sigma").get<std::size_t>();
    s.seed = j.at("seed").get<std::uint64_t>();
    const json& noe = j.at("noe");
    s.noe = {.speed_mps = noe.at("speed_mps").get<double>(),
             .height_m = noe.at("height_m").get<double>(),
             .duration_s = noe.at("duration_s").get<double>(),
             .speed_before_mps = noe.at("speed_before_mps").get<double>()};
    s.limited = j.at("limited").get<bool>();
    s.aircraft = aircraft_from_json(j.at("aircraft"), "robustness settings: aircraft");
    s.limits = study::limits_from_json(j.at("actuator_limits"));
    s.integrator = j.at("integrator").get<std::string>();
    if (j.at("row_format").get<int>() != 1) throw InputError("robustness: unknown row format");
    check(s);
    return s;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("robustness settings: {}", e.what()));
  }
}

std::vector<std::string> robustness_runs(const RobustnessSettings& s) {
  std::vector<std::string> runs = {"feedback_only_ideal", "feedforward_feedback_ideal"};
  if (s.limited) {
    runs.push_back("feedback_only_limited");
    runs.push_back("feedforward_feedback_limited");
  }
  // The integral controller after the paper's two, so that their columns stay where they were.
  runs.push_back("feedforward_feedback_integral_ideal");
  if (s.limited) runs.push_back("feedforward_feedback_integral_limited");
  return runs;
}

RobustnessStudy::RobustnessStudy(RobustnessSettings settings) : settings_(std::move(settings)) {
  check(settings_);
  command_ = std::make_shared<const NoeManeuver>(settings_.noe);
  // Designed once on the nominal aircraft and shared, read-only, by every case and thread; the
  // paper's two controllers and the integral one on one feedforward.
  Scenario nominal = scenario_in_code("robustness", settings_.aircraft, "nominal aircraft",
                                      command_, settings_.noe.duration_s);
  const auto feedforward =
      feedforward_reference(design_model(nominal), command_, design_airspeed_mps(nominal));
  const DesignContext ideal = design_context(nominal, feedforward);
  feedback_only_ = registered_controller("feedback_only").make(ideal);
  feedforward_ = registered_controller("feedforward_feedback").make(ideal);
  const RunController integral = registered_controller("feedforward_feedback_integral");
  integral_ideal_ = integral.make(ideal);
  // The one driving limited actuators knows their limits (its anti-windup).
  nominal.actuators = {.mode = ActuatorMode::limited, .limits = settings_.limits};
  integral_limited_ = integral.make(design_context(nominal, feedforward));
}

std::shared_ptr<const Controller> RobustnessStudy::controller_of(const std::string& run) const {
  if (run.starts_with("feedforward_feedback_integral")) {
    return run.ends_with("_limited") ? integral_limited_ : integral_ideal_;
  }
  return run.starts_with("feedforward") ? feedforward_ : feedback_only_;
}

json RobustnessStudy::settings() const {
  return to_json(settings_);
}

std::size_t RobustnessStudy::case_count() const {
  return 1 + settings_.sigmas.size() * settings_.samples;
}

double RobustnessStudy::sigma_of(std::size_t index) const {
  return index == 0 ? 0.0 : settings_.sigmas[(index - 1) / settings_.samples];
}

AerodynamicFactors RobustnessStudy::factors_of(std::size_t index) const {
  if (index >= case_count()) throw InputError(fmt::format("robustness: no case {}", index));
  std::array<double, kPerturbedCoefficients> z{};
  if (index > 0) {
    CaseRandom random(settings_.seed, index);
    for (double& x : z) x = random.normal();
  }
  return lognormal_factors(sigma_of(index), z);
}

AircraftData RobustnessStudy::aircraft_of(std::size_t index) const {
  const double sigma = sigma_of(index);
  const std::string label = index == 0 ? "robustness case 0 (nominal)"
                                       : fmt::format("robustness case {} (sigma {} %, seed {})",
                                                     index, 100.0 * sigma, settings_.seed);
  return perturb(settings_.aircraft, factors_of(index), label);
}

json RobustnessStudy::compute_row(std::size_t index) const {
  const AerodynamicFactors factors = factors_of(index);
  json row = {{"index", index},
              {"sigma", sigma_of(index)},
              {"sample", index == 0 ? 0 : (index - 1) % settings_.samples}};
  for (std::size_t i = 0; i < factors.size(); ++i) {
    row["factors"][perturbed_coefficient_names()[i]] = factors[i];
  }
  // The true aircraft and its level trim: a perturbation can leave it without one (or with data
  // the model cannot use). That is a result of the case: nothing is flown.
  std::shared_ptr<const Plant> ideal, limited;
  TrimPoint trim;
  try {
    const AircraftData aircraft = aircraft_of(index);
    ideal = std::make_shared<const Plant>(aircraft,
                                          Actuators{ActuatorMode::ideal, settings_.limits, false});
    trim = trim_level_flight(ideal->model(), settings_.noe.speed_mps);
    if (settings_.limited) {
      limited = std::make_shared<const Plant>(
          aircraft, Actuators{ActuatorMode::limited, settings_.limits, false});
    }
  } catch (const InputError& e) {
    row["trim_theta_rad"] = nullptr;
    CaseOutcome outcome;
    outcome.run_class = RunClass::no_trim;
    outcome.message = e.what();
    for (const std::string& run : robustness_runs(settings_)) row["runs"][run] = to_json(outcome);
    return row;
  }
  row["trim_theta_rad"] = trim.theta;
  SimulationOptions options;
  options.duration_s = settings_.noe.duration_s;
  for (const std::string& run : robustness_runs(settings_)) {
    if (row["runs"].contains(run)) continue;
    options.ode = study_integrator(settings_.integrator, !run.starts_with("feedback_only"));
    const std::shared_ptr<const Controller> controller = controller_of(run);
    const SweepCase c{run.ends_with("_limited") ? limited : ideal,
                      [controller] { return controller; }, trim.state, options, trim.theta};
    // The paper's two controllers fly the same law on both plants: a limited run that no limit
    // touches is the ideal one (run_ideal_and_limited).
    if (limited && run.ends_with("_ideal") && !run.starts_with("feedforward_feedback_integral")) {
      const std::string twin = run.substr(0, run.size() - 6) + "_limited";
      const auto [on_ideal, on_limited] = run_ideal_and_limited(c, limited);
      row["runs"][run] = to_json(on_ideal);
      row["runs"][twin] = to_json(on_limited);
      continue;
    }
    row["runs"][run] = to_json(ctol::run_and_classify(c));
  }
  return row;
}

std::string RobustnessStudy::table(const std::vector<json>& rows) const {
  std::vector<std::string> header = {"index", "sigma", "sample"};
  for (const char* name : perturbed_coefficient_names())
    header.push_back(std::string("factor_") + name);
  header.push_back("trim_theta_rad");
  const std::vector<std::string> runs = robustness_runs(settings_);
  for (const std::string& run : runs) study::add_run_columns(header, run);
  std::string text = study::csv_line(header);
  for (const json& row : rows) {
    std::vector<std::string> fields = {std::to_string(row.at("index").get<std::size_t>()),
                                       study::csv_number(row.at("sigma").get<double>()),
                                       std::to_string(row.at("sample").get<std::size_t>())};
    for (const char* name : perturbed_coefficient_names()) {
      fields.push_back(study::csv_number(row.at("factors").at(name).get<double>()));
    }
    if (!row.contains("trim_theta_rad"))
      throw InputError("robustness: a row has no trim_theta_rad");
    fields.push_back(study::csv_number(number_at(row, "trim_theta_rad")));
    for (const std::string& run : runs) study::add_run_fields(fields, row.at("runs").at(run));
    text += study::csv_line(fields);
  }
  return text;
}

double percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double h = p * static_cast<double>(values.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  const double fraction = h - static_cast<double>(lo);
  if (fraction == 0.0) return values[lo];
  if (std::isinf(values[hi])) return values[hi];
  return values[lo] + fraction * (values[hi] - values[lo]);
}

json RobustnessStudy::summary(const std::vector<json>& rows) const {
  const std::vector<std::string> runs = robustness_runs(settings_);
  // Per run and sigma: the errors (failures as +inf) and the classes.
  std::map<std::string, std::map<double, std::vector<double>>> errors;
  std::map<std::string, std::map<double, std::vector<std::string>>> classes;
  json document = {{"cases", rows.size()}};
  for (const json& row : rows) {
    const double sigma = row.at("sigma").get<double>();
    for (const std::string& run : runs) {
      const json& entry = row.at("runs").at(run);
      const std::string run_class = entry.at("class").get<std::string>();
      if (sigma == 0.0) {
        document["nominal"][run] = entry;
        continue;
      }
      // A limited run beyond its limits still flew the manoeuvre: its error counts.
      const bool flew = run_class == "ok" || run_class == "actuator_limits_exceeded";
      errors[run][sigma].push_back(flew ? number_at(entry, "max_total_error_m")
                                        : std::numeric_limits<double>::infinity());
      classes[run][sigma].push_back(run_class);
    }
  }
  for (const std::string& run : runs) {
    json per_sigma = json::array();
    for (const auto& [sigma, values] : errors[run]) {
      const std::vector<std::string>& c = classes[run][sigma];
      const double n = static_cast<double>(values.size());
      json entry = {{"sigma", sigma},
                    {"samples", values.size()},
                    {"classes", study::class_counts(c, all_run_classes())},
                    {"fraction_diverged",
                     static_cast<double>(std::count(c.begin(), c.end(), "diverged")) / n}};
      for (const auto& [name, p] :
           {std::pair{"p50", 0.5}, std::pair{"p90", 0.9}, std::pair{"p99", 0.99}}) {
        entry["max_total_error_m"][name] = number_or_null(percentile(values, p));
      }
      per_sigma.push_back(entry);
    }
    document["per_sigma"][run] = per_sigma;
  }
  return document;
}

}  // namespace ctol
