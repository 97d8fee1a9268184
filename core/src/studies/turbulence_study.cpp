#include "ctol/studies/turbulence_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "study_common.hpp"

namespace ctol {

using nlohmann::json;

namespace {

json integrator_parameters(const TurbulenceSettings& s) {
  return {{"relative_tolerance", s.relative_tolerance}};
}

void check(const TurbulenceSettings& s) {
  if (s.intensities.empty()) throw InputError("turbulence: no intensity given");
  for (const TurbulenceIntensity i : s.intensities) {
    if (i == TurbulenceIntensity::none) {
      throw InputError("turbulence: still air is case 0, not an intensity of the study");
    }
  }
  if (s.seeds < 1) throw InputError("turbulence: --seeds must be at least 1");
  turbulence_case_count(s);
  dryden_low_altitude(TurbulenceIntensity::light, s.height_above_ground_m);  // in range
  if (!(s.noe.duration_s > 0.0) || !(s.noe.speed_mps > 0.0)) {
    throw InputError("turbulence: the NOE needs a positive duration and speed");
  }
  if (s.methods.empty()) throw InputError("turbulence: no method given");
  for (const std::string& m : s.methods) ControllerRegistry::instance().find(m);
  validate(s.limits);
  integrator_options(s.integrator, integrator_parameters(s));
}

std::vector<std::string> intensity_names(const TurbulenceSettings& s) {
  std::vector<std::string> names;
  for (const TurbulenceIntensity i : s.intensities) names.emplace_back(to_string(i));
  return names;
}

}  // namespace

TurbulenceSettings turbulence_smoke_settings() {
  TurbulenceSettings s;
  s.seeds = 2;
  return s;
}

std::uint64_t turbulence_case_count(const TurbulenceSettings& s) {
  if (s.seeds > kMaxStudyCases ||
      (s.seeds > 0 && s.intensities.size() > (kMaxStudyCases - 1) / s.seeds)) {
    throw InputError(fmt::format(
        "turbulence: {} intensities x {} seeds is more than a study may have ({} cases)",
        s.intensities.size(), s.seeds, kMaxStudyCases));
  }
  return 1 + s.intensities.size() * s.seeds;
}

json to_json(const TurbulenceSettings& s) {
  return {{"intensities", intensity_names(s)},
          {"seeds_per_intensity", s.seeds},
          {"first_seed", s.first_seed},
          {"height_above_ground_m", s.height_above_ground_m},
          {"model", "Dryden, MIL-F-8785C low altitude; sum of sinusoids (turbulence.hpp)"},
          {"noe",
           {{"speed_mps", s.noe.speed_mps},
            {"height_m", s.noe.height_m},
            {"duration_s", s.noe.duration_s},
            {"speed_before_mps", s.noe.speed_before_mps}}},
          {"methods", s.methods},
          {"start", "level trim of the aircraft"},
          {"aircraft", to_json(s.aircraft)},
          {"actuator_limits", study::limits_to_json(s.limits)},
          {"integrator", s.integrator},
          {"relative_tolerance", s.relative_tolerance},
          {"row_format", 1}};
}

TurbulenceSettings turbulence_settings_from_json(const json& j) {
  try {
    TurbulenceSettings s;
    s.intensities.clear();
    for (const auto& name : j.at("intensities").get<std::vector<std::string>>()) {
      s.intensities.push_back(turbulence_intensity_from_string(name));
    }
    s.seeds = j.at("seeds_per_intensity").get<std::size_t>();
    s.first_seed = j.at("first_seed").get<std::uint64_t>();
    s.height_above_ground_m = j.at("height_above_ground_m").get<double>();
    const json& noe = j.at("noe");
    s.noe = {.speed_mps = noe.at("speed_mps").get<double>(),
             .height_m = noe.at("height_m").get<double>(),
             .duration_s = noe.at("duration_s").get<double>(),
             .speed_before_mps = noe.at("speed_before_mps").get<double>()};
    s.methods = j.at("methods").get<std::vector<std::string>>();
    s.aircraft = aircraft_from_json(j.at("aircraft"), "turbulence settings: aircraft");
    s.limits = study::limits_from_json(j.at("actuator_limits"));
    s.integrator = j.at("integrator").get<std::string>();
    s.relative_tolerance = j.at("relative_tolerance").get<double>();
    if (j.at("row_format").get<int>() != 1) throw InputError("turbulence: unknown row format");
    check(s);
    return s;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("turbulence settings: {}", e.what()));
  }
}

TurbulenceStudy::TurbulenceStudy(TurbulenceSettings settings) : settings_(std::move(settings)) {
  check(settings_);
  const ScaledModel design = scale(settings_.aircraft);
  command_ = std::make_shared<const NoeManeuver>(settings_.noe);
  trim_ = trim_level_flight(design, settings_.noe.speed_mps);
  // The runs start in the aircraft's level trim. One feedforward for the methods that need it;
  // every controller designed once and shared, read-only, by every case and thread.
  Scenario still_air = scenario_in_code("turbulence", settings_.aircraft, "aircraft", command_,
                                        settings_.noe.duration_s);
  still_air.initial_state = InitialStateKind::trim;
  const DesignContext context =
      design_context(still_air, feedforward_reference(design, command_, settings_.noe.speed_mps));
  for (const std::string& method : settings_.methods) {
    controllers_.push_back(registered_controller(method).make(context));
  }
}

json TurbulenceStudy::settings() const {
  return to_json(settings_);
}

std::size_t TurbulenceStudy::case_count() const {
  return static_cast<std::size_t>(turbulence_case_count(settings_));
}

GustFieldOptions TurbulenceStudy::gust_options() const {
  GustFieldOptions options;
  options.tabulated_s = settings_.noe.duration_s + 1.0;  // the integrator may step past the end
  return options;
}

Disturbance TurbulenceStudy::disturbance_of(std::size_t index) const {
  if (index >= case_count()) throw InputError(fmt::format("turbulence: no case {}", index));
  Disturbance d;
  d.height_above_ground_m = settings_.height_above_ground_m;
  if (index == 0) return d;
  d.intensity = settings_.intensities[(index - 1) / settings_.seeds];
  d.seed = settings_.first_seed + (index - 1) % settings_.seeds;
  return d;
}

json TurbulenceStudy::compute_row(std::size_t index) const {
  const Disturbance d = disturbance_of(index);
  std::shared_ptr<const GustField> gusts;
  if (d.intensity != TurbulenceIntensity::none) {
    gusts = std::make_shared<const GustField>(d, settings_.noe.speed_mps, gust_options());
  }
  const auto plant = std::make_shared<const Plant>(
      settings_.aircraft, Actuators{ActuatorMode::ideal, settings_.limits, false}, gusts);
  SimulationOptions options;
  options.duration_s = settings_.noe.duration_s;
  options.ode = integrator_options(settings_.integrator, integrator_parameters(settings_));
  json row = {{"index", index}, {"intensity", to_string(d.intensity)}, {"seed", d.seed}};
  for (std::size_t m = 0; m < controllers_.size(); ++m) {
    const std::shared_ptr<const Controller> controller = controllers_[m];
    const SweepCase c{plant, [controller] { return controller; }, trim_.state, options,
                      trim_.theta};
    row["runs"][settings_.methods[m]] = to_json(ctol::run_and_classify(c));
  }
  return row;
}

std::string TurbulenceStudy::table(const std::vector<json>& rows) const {
  std::vector<std::string> header = {"index", "intensity", "seed"};
  for (const std::string& m : settings_.methods) study::add_run_columns(header, m);
  std::string text = study::csv_line(header);
  for (const json& row : rows) {
    std::vector<std::string> fields = {std::to_string(row.at("index").get<std::size_t>()),
                                       row.at("intensity").get<std::string>(),
                                       std::to_string(row.at("seed").get<std::uint64_t>())};
    for (const std::string& m : settings_.methods) {
      study::add_run_fields(fields, row.at("runs").at(m));
    }
    text += study::csv_line(fields);
  }
  return text;
}

json TurbulenceStudy::summary(const std::vector<json>& rows) const {
  std::map<std::string, std::map<std::string, std::vector<double>>> errors;
  std::map<std::string, std::map<std::string, std::vector<std::string>>> classes;
  std::map<std::string, std::map<std::string, std::size_t>> beyond_limits;
  json document = {{"cases", rows.size()}};
  for (const json& row : rows) {
    const std::string intensity = row.at("intensity").get<std::string>();
    for (const std::string& m : settings_.methods) {
      const json& entry = row.at("runs").at(m);
      const std::string run_class = entry.at("class").get<std::string>();
      if (intensity == "none") {
        document["still_air"][m] = entry;
        continue;
      }
      errors[m][intensity].push_back(run_class == "ok" ? number_at(entry, "max_total_error_m")
                                                       : std::numeric_limits<double>::infinity());
      classes[m][intensity].push_back(run_class);
      if (entry.at("feasible").is_boolean() && !entry.at("feasible").get<bool>()) {
        ++beyond_limits[m][intensity];
      }
    }
  }
  for (const std::string& m : settings_.methods) {
    json per_intensity = json::array();
    for (const std::string& intensity : intensity_names(settings_)) {
      if (!errors[m].contains(intensity)) continue;
      const std::vector<double>& values = errors[m][intensity];
      const std::vector<std::string>& c = classes[m][intensity];
      const double n = static_cast<double>(values.size());
      json entry = {
          {"intensity", intensity},
          {"runs", values.size()},
          {"classes", study::class_counts(c, flown_run_classes())},
          {"fraction_diverged",
           static_cast<double>(std::count(c.begin(), c.end(), "diverged")) / n},
          {"fraction_beyond_limits", static_cast<double>(beyond_limits[m][intensity]) / n}};
      for (const auto& [name, p] :
           {std::pair{"p50", 0.5}, std::pair{"p90", 0.9}, std::pair{"p99", 0.99}}) {
        entry["max_total_error_m"][name] = number_or_null(percentile(values, p));
      }
      per_intensity.push_back(entry);
    }
    document["per_intensity"][m] = per_intensity;
  }
  return document;
}

std::vector<std::pair<std::string, std::string>> TurbulenceStudy::extra_files(
    const std::vector<json>&) const {
  std::vector<double> times;
  const double step = SimulationOptions{}.output_step_s;
  const auto count = static_cast<std::size_t>(std::llround(settings_.noe.duration_s / step));
  for (std::size_t i = 0; i <= count; ++i) times.push_back(static_cast<double>(i) * step);
  std::vector<std::pair<std::string, std::string>> files;
  for (std::size_t i = 0; i < settings_.intensities.size(); ++i) {
    const Disturbance d = disturbance_of(1 + i * settings_.seeds);
    const GustField gusts(d, settings_.noe.speed_mps, gust_options());
    files.emplace_back(fmt::format("gusts_{}_seed{}.csv", to_string(d.intensity), d.seed),
                       gust_table(gusts, times).to_string());
  }
  return files;
}

}  // namespace ctol
