#include "ctol/studies/ilc_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <tuple>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/scenario.hpp"
#include "ctol/studies/robustness_study.hpp"
#include "study_common.hpp"

namespace ctol {

using nlohmann::json;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
using study::kNaN;
constexpr std::size_t kMaxIlcTrials = 100;

// The robustness study whose draw the perturbed aircraft are: its default settings (seed 1,
// 500 samples per sigma of 5, 10 and 20 %) on the study's nominal aircraft.
RobustnessSettings robustness_draw(const IlcStudySettings& s) {
  RobustnessSettings r;
  r.aircraft = s.aircraft;
  r.limits = s.limits;
  r.noe = s.noe;
  return r;
}

std::size_t sigma_index(const RobustnessSettings& r, double sigma) {
  for (std::size_t i = 0; i < r.sigmas.size(); ++i) {
    if (r.sigmas[i] == sigma) return i;
  }
  throw InputError(fmt::format("ilc: sigma {} is none of the robustness study's ({})", sigma,
                               fmt::join(r.sigmas, ", ")));
}

void check(const IlcStudySettings& s) {
  const RobustnessSettings r = robustness_draw(s);
  for (const double sigma : s.sigmas) sigma_index(r, sigma);
  for (std::size_t i = 0; i < s.sigmas.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (s.sigmas[i] == s.sigmas[j]) throw InputError("ilc: a sigma is given twice");
    }
  }
  if (s.samples > r.samples) {
    throw InputError(
        fmt::format("ilc: at most the robustness study's {} samples per sigma", r.samples));
  }
  if (s.trials > kMaxIlcTrials)
    throw InputError(fmt::format("ilc: at most {} trials", kMaxIlcTrials));
  if (!(s.q_cutoff_hz > 0.0) || !(s.input_weight > 0.0) || !(s.input_norm_weight >= 0.0)) {
    throw InputError(
        "ilc: the Q cutoff and the input weight must be positive, the input norm "
        "weight not negative");
  }
  if (!(s.noe.duration_s > 0.0) || !(s.noe.speed_mps > 0.0)) {
    throw InputError("ilc: the NOE needs a positive duration and speed");
  }
  validate(s.limits);
}

double error_of(const json& trial) {
  if (!trial.at("failure").is_null()) return kInf;
  return number_at(trial, "max_total_error_m");
}

// A row's error per trial 0..N: +inf for a trial that failed or was never flown.
std::vector<double> errors_of(const json& row, std::size_t trials) {
  std::vector<double> e(trials + 1, kInf);
  for (const json& t : row.at("trials")) {
    const auto j = t.at("trial").get<std::size_t>();
    if (j <= trials) e[j] = error_of(t);
  }
  return e;
}

// A row's within_limits per trial 0..N: 1, 0, or NaN (ideal actuators, or not flown).
std::vector<double> limits_of(const json& row, std::size_t trials) {
  std::vector<double> w(trials + 1, kNaN);
  for (const json& t : row.at("trials")) {
    const auto j = t.at("trial").get<std::size_t>();
    if (j <= trials && t.at("within_limits").is_boolean()) {
      w[j] = t.at("within_limits").get<bool>() ? 1.0 : 0.0;
    }
  }
  return w;
}

json first_trial(const std::vector<double>& e, double level, bool strictly, std::size_t from) {
  for (std::size_t j = from; j < e.size(); ++j) {
    if (strictly ? e[j] < level : e[j] <= level) return j;
  }
  return nullptr;
}

std::string group_of(double sigma) {
  return sigma == 0.0 ? std::string("nominal") : fmt::format("sigma_{:g}", 100.0 * sigma);
}

std::string text(const json& value, const char* format) {
  if (value.is_null()) return "-";
  return fmt::format(fmt::runtime(format), value.get<double>());
}

}  // namespace

const std::vector<std::string>& ilc_actuators() {
  static const std::vector<std::string> names = {"ideal", "limited"};
  return names;
}

const std::vector<std::string>& ilc_starts() {
  static const std::vector<std::string> names = {"stable_inversion", "trim"};
  return names;
}

IlcStudySettings ilc_smoke_settings() {
  IlcStudySettings s;
  s.sigmas = {0.10};
  s.samples = 1;
  s.trials = 2;
  s.noe.height_m = 50.0;
  s.noe.duration_s = 20.0;
  return s;
}

json to_json(const IlcStudySettings& s) {
  return {{"sigmas", s.sigmas},
          {"samples_per_sigma", s.samples},
          {"perturbed_aircraft",
           "robustness study's draw: seed 1, 500 samples per sigma of 5, 10, 20 %; sample k of "
           "sigma i is its case 1 + i * 500 + k"},
          {"trials", s.trials},
          {"q_cutoff_hz", s.q_cutoff_hz},
          {"input_weight", s.input_weight},
          {"input_norm_weight", s.input_norm_weight},
          {"noe",
           {{"speed_mps", s.noe.speed_mps},
            {"height_m", s.noe.height_m},
            {"duration_s", s.noe.duration_s},
            {"speed_before_mps", s.noe.speed_before_mps}}},
          {"start", "level trim of the flown aircraft"},
          {"integrator", "cvode_adams, rtol 1e-10, atol 1e-12"},
          {"aircraft", to_json(s.aircraft)},
          {"actuator_limits", study::limits_to_json(s.limits)},
          {"row_format", 1}};
}

IlcStudySettings ilc_settings_from_json(const json& j) {
  try {
    IlcStudySettings s;
    s.sigmas = j.at("sigmas").get<std::vector<double>>();
    s.samples = j.at("samples_per_sigma").get<std::size_t>();
    s.trials = j.at("trials").get<std::size_t>();
    s.q_cutoff_hz = j.at("q_cutoff_hz").get<double>();
    s.input_weight = j.at("input_weight").get<double>();
    s.input_norm_weight = j.at("input_norm_weight").get<double>();
    const json& noe = j.at("noe");
    s.noe = {.speed_mps = noe.at("speed_mps").get<double>(),
             .height_m = noe.at("height_m").get<double>(),
             .duration_s = noe.at("duration_s").get<double>(),
             .speed_before_mps = noe.at("speed_before_mps").get<double>()};
    s.aircraft = aircraft_from_json(j.at("aircraft"), "ilc settings: aircraft");
    s.limits = study::limits_from_json(j.at("actuator_limits"));
    if (j.at("row_format").get<int>() != 1) throw InputError("ilc: unknown row format");
    check(s);
    return s;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("ilc settings: {}", e.what()));
  }
}

IlcStudy::IlcStudy(IlcStudySettings settings) : settings_(std::move(settings)) {
  check(settings_);
  command_ = std::make_shared<const NoeManeuver>(settings_.noe);
  // One feedforward on the nominal design model, shared by every case.
  Scenario nominal = scenario_in_code("ilc", settings_.aircraft, "nominal aircraft", command_,
                                      settings_.noe.duration_s);
  feedforward_ =
      feedforward_reference(design_model(nominal), command_, design_airspeed_mps(nominal));
  const RobustnessSettings draw = robustness_draw(settings_);
  const RobustnessStudy robustness(draw);
  aircraft_.push_back(settings_.aircraft);
  robustness_cases_.push_back(0);
  for (const double sigma : settings_.sigmas) {
    const std::size_t i = sigma_index(draw, sigma);
    for (std::size_t k = 0; k < settings_.samples; ++k) {
      const std::uint64_t c = 1 + i * draw.samples + k;
      robustness_cases_.push_back(c);
      aircraft_.push_back(robustness.aircraft_of(c));
    }
  }
}

std::size_t IlcStudy::aircraft_count() const {
  return 1 + settings_.sigmas.size() * settings_.samples;
}

AircraftData IlcStudy::aircraft_of(std::size_t a) const {
  if (a >= aircraft_.size()) throw InputError(fmt::format("ilc: no aircraft {}", a));
  return aircraft_[a];
}

json IlcStudy::settings() const {
  return to_json(settings_);
}

std::size_t IlcStudy::case_count() const {
  return aircraft_count() * ilc_actuators().size() * ilc_starts().size();
}

json IlcStudy::compute_row(std::size_t index) const {
  if (index >= case_count()) throw InputError(fmt::format("ilc: no case {}", index));
  const std::size_t a = index / 4, m = (index / 2) % 2, s = index % 2;
  const double sigma = a == 0 ? 0.0 : settings_.sigmas[(a - 1) / settings_.samples];
  json row = {{"index", index},
              {"aircraft", a},
              {"robustness_case", robustness_cases_[a]},
              {"sigma", sigma},
              {"sample", a == 0 ? 0 : (a - 1) % settings_.samples},
              {"actuators", ilc_actuators()[m]},
              {"start", ilc_starts()[s]},
              {"trim_theta_rad", nullptr},
              {"class", "ok"},
              {"message", ""},
              {"trials", json::array()}};
  Scenario scenario = scenario_in_code("ilc", settings_.aircraft, "nominal aircraft", command_,
                                       settings_.noe.duration_s);
  scenario.flown_aircraft = aircraft_[a];
  scenario.flown_aircraft_source =
      a == 0 ? "nominal aircraft" : fmt::format("robustness case {}", robustness_cases_[a]);
  scenario.initial_state = InitialStateKind::trim;
  scenario.actuators = {.mode = m == 0 ? ActuatorMode::ideal : ActuatorMode::limited,
                        .limits = settings_.limits,
                        .dynamics = false};
  try {
    row["trim_theta_rad"] =
        trim_level_flight(scale(scenario.flown_aircraft), settings_.noe.speed_mps).theta;
  } catch (const InputError& e) {
    row["class"] = "no_trim";
    row["message"] = e.what();
    return row;
  }
  const DesignContext context = design_context(scenario, feedforward_);
  LearningSettings learning;
  learning.trials = settings_.trials;
  learning.start = s == 0 ? LearningStart::stable_inversion : LearningStart::trim;
  learning.q_cutoff_hz = settings_.q_cutoff_hz;
  learning.input_weight = settings_.input_weight;
  learning.input_norm_weight = settings_.input_norm_weight;
  try {
    const LearningOutcome outcome = learn_feedforward(context, learning);
    for (const LearningTrial& t : outcome.trials) row["trials"].push_back(to_json(t));
    if (outcome.stopped) {
      row["class"] = "stopped";
      row["message"] = *outcome.stopped;
    } else {
      const TrialFlight last = context.fly_trial(*outcome.controller);
      row["trials"].push_back(
          to_json(learning_trial(outcome.next_trial, last, *outcome.controller)));
      if (last.failure) {
        row["class"] = "stopped";
        row["message"] = fmt::format("trial {} stopped at {:.2f} s: {}", outcome.next_trial,
                                     last.failed_at_s, *last.failure);
      }
    }
  } catch (const InversionError& e) {
    row["class"] = "inversion_failed";
    row["message"] = e.what();
  }
  return row;
}

std::string IlcStudy::table(const std::vector<json>& rows) const {
  // The stable inversion's error per aircraft and actuators: trial 0 from it.
  std::map<std::pair<std::size_t, std::string>, double> reference;
  for (const json& row : rows) {
    if (row.at("start") != "stable_inversion") continue;
    const std::vector<double> e = errors_of(row, settings_.trials);
    reference[{row.at("aircraft").get<std::size_t>(), row.at("actuators").get<std::string>()}] =
        e[0];
  }
  std::string out = study::csv_line(
      {"index", "aircraft", "robustness_case", "sigma", "sample", "actuators", "start", "class",
       "trial", "max_total_error_m", "rms_total_error_m", "max_abs_ex_m", "max_abs_ez_m",
       "max_abs_correction_x_g", "max_abs_correction_z_g", "failed_at_s", "within_limits",
       "stable_inversion_max_total_error_m"});
  for (const json& row : rows) {
    const auto key =
        std::pair{row.at("aircraft").get<std::size_t>(), row.at("actuators").get<std::string>()};
    const double si = reference.contains(key) ? reference.at(key) : kNaN;
    const std::vector<std::string> head = {
        std::to_string(row.at("index").get<std::size_t>()),
        std::to_string(row.at("aircraft").get<std::size_t>()),
        std::to_string(row.at("robustness_case").get<std::uint64_t>()),
        study::csv_number(row.at("sigma").get<double>()),
        std::to_string(row.at("sample").get<std::size_t>()),
        row.at("actuators").get<std::string>(),
        row.at("start").get<std::string>(),
        row.at("class").get<std::string>()};
    for (const json& t : row.at("trials")) {
      std::vector<std::string> fields = head;
      fields.push_back(std::to_string(t.at("trial").get<std::size_t>()));
      for (const char* key :
           {"max_total_error_m", "rms_total_error_m", "max_abs_ex_m", "max_abs_ez_m",
            "max_abs_correction_x_g", "max_abs_correction_z_g", "failed_at_s"}) {
        fields.push_back(study::csv_number(number_at(t, key)));
      }
      fields.push_back(study::csv_flag(t.at("within_limits")));
      fields.push_back(study::csv_number(si));
      out += study::csv_line(fields);
    }
  }
  return out;
}

namespace {

using CaseKey = std::tuple<std::size_t, std::string, std::string>;  // aircraft, actuators, start

// What the summary reads of the rows: per case the errors and within_limits per trial, per
// aircraft and actuators the stable inversion's error, per aircraft its sigma.
struct RowTables {
  std::map<CaseKey, std::vector<double>> errors, within;
  std::map<std::pair<std::size_t, std::string>, double> reference;
  std::map<std::size_t, double> sigma_of;
  std::map<std::string, std::size_t> classes;
};

RowTables tables_of(const std::vector<json>& rows, std::size_t trials) {
  RowTables t;
  for (const json& row : rows) {
    const auto a = row.at("aircraft").get<std::size_t>();
    const std::string m = row.at("actuators").get<std::string>();
    const std::string s = row.at("start").get<std::string>();
    const std::vector<double> e = errors_of(row, trials);
    t.errors[{a, m, s}] = e;
    t.within[{a, m, s}] = limits_of(row, trials);
    if (s == "stable_inversion") t.reference[{a, m}] = e[0];
    t.sigma_of[a] = row.at("sigma").get<double>();
    ++t.classes[row.at("class").get<std::string>()];
  }
  return t;
}

json quantiles(const std::vector<double>& values, bool with_p90 = true) {
  json q = {{"p50", number_or_null(percentile(values, 0.5))},
            {"max", number_or_null(percentile(values, 1.0))}};
  if (with_p90) q["p90"] = number_or_null(percentile(values, 0.9));
  return q;
}

// The nominal aircraft's entry for actuators m and start s (null when the rows lack it).
json nominal_entry(const RowTables& t, const std::string& m, const std::string& s,
                   std::size_t trials) {
  if (!t.errors.contains({0, m, s}) || !t.reference.contains({0, m})) return nullptr;
  const std::vector<double>& e = t.errors.at({0, m, s});
  const double si = t.reference.at({0, m});
  json per_trial = json::array();
  for (const double x : e) per_trial.push_back(number_or_null(std::isinf(x) ? kNaN : x));
  json within = json::array();
  for (const double x : t.within.at({0, m, s})) {
    within.push_back(std::isnan(x) ? json(nullptr) : json(x == 1.0));
  }
  return {{"stable_inversion_max_total_error_m", number_or_null(si)},
          {"max_total_error_m", per_trial},
          {"first_trial_within_1_1x", first_trial(e, 1.1 * si, false, 0)},
          {"first_trial_below", first_trial(e, si, true, 1)},
          {"within_limits", within},
          {"ratio_at_last_trial", number_or_null(e[trials] / si)}};
}

// The samples of `sigma` for actuators m and start s (null when the rows have none).
json sigma_entry(const RowTables& t, double sigma, const std::string& m, const std::string& s,
                 std::size_t trials) {
  std::vector<std::vector<double>> e_by_trial(trials + 1), r_by_trial(trials + 1);
  std::vector<double> within_count(trials + 1, 0.0), watched(trials + 1, 0.0);
  std::vector<double> si_values, to_below;
  std::size_t never_below = 0;
  for (const auto& [a, sg] : t.sigma_of) {
    if (sg != sigma || !t.errors.contains({a, m, s}) || !t.reference.contains({a, m})) continue;
    const std::vector<double>& e = t.errors.at({a, m, s});
    const std::vector<double>& w = t.within.at({a, m, s});
    const double si = t.reference.at({a, m});
    si_values.push_back(si);
    for (std::size_t j = 0; j <= trials; ++j) {
      e_by_trial[j].push_back(e[j]);
      r_by_trial[j].push_back(std::isfinite(si) ? e[j] / si : kInf);
      if (!std::isnan(w[j])) {
        within_count[j] += w[j];
        watched[j] += 1.0;
      }
    }
    const json below = first_trial(e, si, true, 1);
    if (below.is_null()) {
      ++never_below;
    } else {
      to_below.push_back(below.get<double>());
    }
  }
  if (si_values.empty()) return nullptr;  // a shard without these rows
  json per_trial = json::array();
  for (std::size_t j = 0; j <= trials; ++j) {
    per_trial.push_back({{"trial", j},
                         {"max_total_error_m", quantiles(e_by_trial[j])},
                         {"ratio_to_stable_inversion", quantiles(r_by_trial[j])},
                         {"fraction_within_limits",
                          watched[j] > 0.0 ? json(within_count[j] / watched[j]) : json(nullptr)}});
  }
  json below = quantiles(to_below, false);
  below["never"] = never_below;
  return {{"sigma", sigma},
          {"actuators", m},
          {"start", s},
          {"samples", si_values.size()},
          {"stable_inversion_max_total_error_m", quantiles(si_values)},
          {"per_trial", per_trial},
          {"trials_to_below_stable_inversion", below}};
}

}  // namespace

json IlcStudy::summary(const std::vector<json>& rows) const {
  const std::size_t N = settings_.trials;
  const RowTables t = tables_of(rows, N);
  json document = {{"cases", rows.size()}, {"trials", N}, {"classes", t.classes}};
  document["nominal"] = json::object();
  document["per_sigma"] = json::array();
  for (const std::string& m : ilc_actuators()) {
    for (const std::string& s : ilc_starts()) {
      json nominal = nominal_entry(t, m, s, N);
      if (!nominal.is_null()) document["nominal"][m][s] = std::move(nominal);
      for (const double sigma : settings_.sigmas) {
        json entry = sigma_entry(t, sigma, m, s, N);
        if (!entry.is_null()) document["per_sigma"].push_back(std::move(entry));
      }
    }
  }
  return document;
}

std::vector<std::pair<std::string, std::string>> IlcStudy::extra_files(
    const std::vector<json>& rows) const {
  const json s = summary(rows);
  std::string curves =
      study::csv_line({"group", "actuators", "start", "trial", "p50_max_total_error_m",
                       "p90_max_total_error_m", "max_max_total_error_m",
                       "p50_ratio_to_stable_inversion", "p50_stable_inversion_max_total_error_m"});
  const auto field = [](const json& v) {
    return study::csv_number(v.is_null() ? kNaN : v.get<double>());
  };
  for (const auto& [m, starts] : s.at("nominal").items()) {
    for (const auto& [start, entry] : starts.items()) {
      const json& si = entry.at("stable_inversion_max_total_error_m");
      const json& e = entry.at("max_total_error_m");
      for (std::size_t j = 0; j < e.size(); ++j) {
        const json ratio = e[j].is_null() || si.is_null()
                               ? json(nullptr)
                               : json(e[j].get<double>() / si.get<double>());
        curves += study::csv_line({"nominal", m, start, std::to_string(j), field(e[j]), field(e[j]),
                                   field(e[j]), field(ratio), field(si)});
      }
    }
  }
  for (const json& entry : s.at("per_sigma")) {
    for (const json& t : entry.at("per_trial")) {
      const json& e = t.at("max_total_error_m");
      curves += study::csv_line(
          {group_of(entry.at("sigma").get<double>()), entry.at("actuators").get<std::string>(),
           entry.at("start").get<std::string>(), std::to_string(t.at("trial").get<std::size_t>()),
           field(e.at("p50")), field(e.at("p90")), field(e.at("max")),
           field(t.at("ratio_to_stable_inversion").at("p50")),
           field(entry.at("stable_inversion_max_total_error_m").at("p50"))});
    }
  }
  return {{"curves.csv", curves}, {"table.md", markdown(s)}};
}

std::string IlcStudy::markdown(const json& s) const {
  const std::size_t N = s.at("trials").get<std::size_t>();
  std::vector<std::size_t> shown = {0, 1, 2, 3, 5};
  if (N > 5) shown.push_back(N);
  shown.erase(std::remove_if(shown.begin(), shown.end(), [&](std::size_t j) { return j > N; }),
              shown.end());
  std::string head;
  std::string rule;
  for (const std::size_t j : shown) {
    head += fmt::format(" trial {} |", j);
    rule += "---:|";
  }
  std::string out = fmt::format(
      "| aircraft | actuators | start | stable inversion (m) |{} within 1.1x from trial | below "
      "from trial |\n|---|---|---|---:|{}---:|---:|\n",
      head, rule);
  for (const auto& [m, starts] : s.at("nominal").items()) {
    for (const auto& [start, entry] : starts.items()) {
      out += fmt::format("| nominal | {} | {} | {} |", m, start,
                         text(entry.at("stable_inversion_max_total_error_m"), "{:.4g}"));
      for (const std::size_t j : shown) {
        out += fmt::format(" {} |", text(entry.at("max_total_error_m")[j], "{:.4g}"));
      }
      out += fmt::format(" {} | {} |\n", text(entry.at("first_trial_within_1_1x"), "{:.0f}"),
                         text(entry.at("first_trial_below"), "{:.0f}"));
    }
  }
  out += fmt::format(
      "\n| sigma | actuators | start | samples | stable inversion p50 (m) |{0} ratio p50 at trial "
      "{1} | ratio max at trial {1} | trials to below (p50, max) | never below | within limits, "
      "trial 0 and {1} |\n|---:|---|---|---:|---:|{2}---:|---:|---:|---:|---:|\n",
      head, N, rule);
  for (const json& entry : s.at("per_sigma")) {
    out += fmt::format("| {:g} % | {} | {} | {} | {} |", 100.0 * entry.at("sigma").get<double>(),
                       entry.at("actuators").get<std::string>(),
                       entry.at("start").get<std::string>(), entry.at("samples").get<std::size_t>(),
                       text(entry.at("stable_inversion_max_total_error_m").at("p50"), "{:.4g}"));
    for (const std::size_t j : shown) {
      out += fmt::format(
          " {} |", text(entry.at("per_trial")[j].at("max_total_error_m").at("p50"), "{:.4g}"));
    }
    const json& last = entry.at("per_trial")[N].at("ratio_to_stable_inversion");
    const json& below = entry.at("trials_to_below_stable_inversion");
    const auto fraction = [](const json& v) {
      return v.is_null() ? std::string("-") : fmt::format("{:.0f} %", 100.0 * v.get<double>());
    };
    out += fmt::format(" {} | {} | {}, {} | {} | {}, {} |\n", text(last.at("p50"), "{:.3g}"),
                       text(last.at("max"), "{:.3g}"), text(below.at("p50"), "{:.0f}"),
                       text(below.at("max"), "{:.0f}"), below.at("never").get<std::size_t>(),
                       fraction(entry.at("per_trial")[0].at("fraction_within_limits")),
                       fraction(entry.at("per_trial")[N].at("fraction_within_limits")));
  }
  out +=
      "\nMedians over the samples (p50): a trial that failed counts as an infinite error. "
      "Trial 0 from the stable inversion is feedforward_feedback's run.\n";
  return out;
}

}  // namespace ctol
