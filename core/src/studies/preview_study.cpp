#include "ctol/studies/preview_study.hpp"

#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <set>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/controllers/controller_registry.hpp"
#include "ctol/foundation/cpu_time.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/preview_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/design_context.hpp"
#include "study_common.hpp"

namespace ctol {

using nlohmann::json;

namespace {

using study::kNaN;

// Every scenario named once (rows and summaries go by the name), and every case's windows within
// the inversion's limit (preview_window_count), before any case runs.
void check_scenarios(const PreviewStudySettings& s) {
  if (s.scenarios.empty()) throw InputError("preview study: no scenario");
  std::set<std::string> names;
  for (const Scenario& scenario : s.scenarios) {
    if (!names.insert(scenario.name).second) {
      throw InputError(fmt::format("preview study: scenario '{}' is given twice", scenario.name));
    }
    const InternalDynamics dynamics(design_model(scenario), scenario.command,
                                    design_airspeed_mps(scenario));
    for (std::size_t i = 0; i < s.previews; ++i) {
      const double tp = preview_time_s(s, i);
      try {
        preview_window_count(dynamics,
                             {.preview_s = tp, .interval_s = std::min(s.interval_s, 0.5 * tp)});
      } catch (const InputError& e) {
        throw InputError(fmt::format("preview study: scenario '{}', Tp {:g} s: {}", scenario.name,
                                     tp, e.what()));
      }
    }
  }
}

// The early start's time: before every window that sees the manoeuvre.
double early_start_s(const PreviewStudySettings& s) {
  return -(s.preview_max_s + s.lead_s);
}

// The printed state; with `at` < 0 placed on the (level) command at that time.
State printed_state(const Scenario& scenario, const ScaledModel& design, double at) {
  State start = paper_initial_state(design_airspeed_mps(scenario), design.g);
  if (at != 0.0) {
    const CommandPoint c = scaled(scenario.command->at(at), design.g);
    start[state_index::x] = c.x;
    start[state_index::z] = c.z;
  }
  return start;
}

const PitchReference& reference_of(const Controller& controller) {
  const auto* tracking = dynamic_cast<const TrackingController*>(&controller);
  if (tracking == nullptr) throw InputError("preview study: not a tracking controller");
  return tracking->reference();
}

// The x at which y (linear) crosses `level` between (x0, y0) and (x1, y1), x log-interpolated.
double crossing(double x0, double y0, double x1, double y1, double level) {
  const double f = std::isfinite(y0) ? (y0 - level) / (y0 - y1) : 1.0;
  return std::exp(std::log(x0) + f * (std::log(x1) - std::log(x0)));
}

// Excess errors below this are the integrator's floor (about 3e-8 m at the scenarios'
// tolerances), not the preview's: the knee and the decay rate use only points above it.
constexpr double kExcessFloorM = 1e-6;

// An excess that measures the preview: above the floor, and above the noncausal error itself
// (below it the max is the start's transient, as from the printed start, not the preview's).
bool above_floor(double excess, double noncausal) {
  return excess > kExcessFloorM && excess > noncausal;
}

// The knee: where the log-log slope d ln(e - e_noncausal) / d ln Tp of the excess error
// reaches -1, from the slopes between neighbouring grid points (at their geometric means,
// log-interpolated). For a pure exp(-lambda Tp) that is Tp = 1/lambda. Null when the slope is
// steeper already between the first two points or never gets there.
json knee(const std::vector<double>& tp, const std::vector<double>& e, double noncausal) {
  std::vector<double> at, slope;
  for (std::size_t i = 0; i + 1 < tp.size(); ++i) {
    const double a = e[i] - noncausal, b = e[i + 1] - noncausal;
    if (!above_floor(a, noncausal) || !above_floor(b, noncausal)) break;
    at.push_back(std::sqrt(tp[i] * tp[i + 1]));
    slope.push_back(std::log(b / a) / std::log(tp[i + 1] / tp[i]));
  }
  for (std::size_t i = 0; i < slope.size(); ++i) {
    if (slope[i] > -1.0) continue;
    if (i == 0) return nullptr;
    return crossing(at[i - 1], slope[i - 1], at[i], slope[i], -1.0);
  }
  return nullptr;
}

// The rate lambda of excess ~ exp(-lambda Tp): least squares of ln(excess) on Tp over the
// points above the floor (null with fewer than three).
json decay_rate(const std::vector<double>& tp, const std::vector<double>& e, double noncausal) {
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < tp.size(); ++i) {
    const double excess = e[i] - noncausal;
    if (!above_floor(excess, noncausal)) continue;
    const double y = std::log(excess);
    n += 1;
    sx += tp[i];
    sy += y;
    sxx += tp[i] * tp[i];
    sxy += tp[i] * y;
  }
  if (n < 3) return nullptr;
  return -(n * sxy - sx * sy) / (n * sxx - sx * sx);
}

// The first Tp (log-interpolated) at which e <= 1.1 e_noncausal.
json first_within_ten_percent(const std::vector<double>& tp, const std::vector<double>& e,
                              double noncausal) {
  const double level = 1.1 * noncausal;
  for (std::size_t i = 0; i < tp.size(); ++i) {
    if (!(e[i] <= level)) continue;
    if (i == 0) return tp[0];
    return crossing(tp[i - 1], e[i - 1], tp[i], e[i], level);
  }
  return nullptr;
}

json within_ten_percent(const std::vector<double>& tp, const std::vector<double>& e,
                        double noncausal) {
  const double level = 1.1 * noncausal;
  std::size_t last_out = tp.size();  // none
  for (std::size_t i = 0; i < tp.size(); ++i) {
    if (!(e[i] <= level)) last_out = i;
  }
  if (last_out == tp.size()) return tp.front();
  if (last_out + 1 == tp.size()) return nullptr;
  return crossing(tp[last_out], e[last_out], tp[last_out + 1], e[last_out + 1], level);
}

// The max total error of an ok run, NaN otherwise.
double error_of(const json& run) {
  return run.at("class") == "ok" ? number_at(run, "max_total_error_m") : kNaN;
}

std::string number_text(const json& value, const char* format) {
  return value.is_null() ? std::string("-")
                         : fmt::format(fmt::runtime(format), value.get<double>());
}

}  // namespace

const std::vector<std::string>& preview_starts() {
  static const std::vector<std::string> starts = {"paper", "exact", "early"};
  return starts;
}

double preview_time_s(const PreviewStudySettings& s, std::size_t i) {
  if (i == 0) return s.preview_min_s;
  if (i + 1 == s.previews) return s.preview_max_s;
  const double f = static_cast<double>(i) / static_cast<double>(s.previews - 1);
  return std::exp(std::log(s.preview_min_s) +
                  f * (std::log(s.preview_max_s) - std::log(s.preview_min_s)));
}

void check_preview_times(const PreviewStudySettings& s) {
  if (s.previews < 2 || s.previews > 1000) {
    throw InputError("preview study: between 2 and 1000 preview times");
  }
  if (!(s.preview_min_s >= kMinPreviewS) || !(s.preview_max_s > s.preview_min_s) ||
      !(s.preview_max_s <= kMaxPreviewS)) {
    throw InputError(fmt::format("preview study: need {} <= {} < {} <= {} s", kMinPreviewS,
                                 s.preview_min_s, s.preview_max_s, kMaxPreviewS));
  }
  if (!(s.interval_s >= kMinPreviewIntervalS) || !(s.interval_s <= 0.5 * kMaxPreviewS)) {
    throw InputError(fmt::format("preview study: the recompute interval must be from {} s to {} s",
                                 kMinPreviewIntervalS, 0.5 * kMaxPreviewS));
  }
  if (!(s.lead_s >= 0.0) || !std::isfinite(s.lead_s)) {
    throw InputError("preview study: the lead must be finite and not negative");
  }
}

PreviewStudy::PreviewStudy(PreviewStudySettings settings) : settings_(std::move(settings)) {
  check_preview_times(settings_);
  check_scenarios(settings_);
}

json PreviewStudy::settings() const {
  json scenarios = json::array();
  for (const Scenario& s : settings_.scenarios) scenarios.push_back(to_json(s));
  return {{"scenarios", scenarios},
          {"previews", settings_.previews},
          {"preview_s", {settings_.preview_min_s, settings_.preview_max_s}},
          {"spacing", "log"},
          {"recompute_interval_s", settings_.interval_s},
          {"early_start_s", early_start_s(settings_)},
          {"starts", preview_starts()}};
}

std::size_t PreviewStudy::case_count() const {
  return settings_.scenarios.size() * (settings_.previews + 1);
}

json PreviewStudy::compute_row(std::size_t index) const {
  if (index >= case_count()) throw InputError(fmt::format("preview study: no case {}", index));
  const Scenario& scenario = settings_.scenarios[index / (settings_.previews + 1)];
  const std::size_t i = index % (settings_.previews + 1);
  const bool noncausal = i == settings_.previews;
  const DesignContext context = design_context(scenario);
  json row = {{"index", index}, {"scenario", scenario.name}};
  const double tp = noncausal ? kNaN : preview_time_s(settings_, i);
  const double interval = noncausal ? kNaN : std::min(settings_.interval_s, 0.5 * tp);
  row.update({{"kind", noncausal ? "noncausal" : "preview"},
              {"preview_s", number_or_null(tp)},
              {"recompute_interval_s", number_or_null(interval)}});
  // The design once for the three starts; an inversion that fails is each run's result.
  const double cpu_start = thread_cpu_seconds();
  std::shared_ptr<const Controller> controller;
  std::exception_ptr design_error;
  try {
    controller = noncausal ? make_controller("feedforward_feedback", context, json::object())
                           : make_controller("feedforward_feedback_preview", context,
                                             {{"preview_s", tp},
                                              {"recompute_interval_s", interval},
                                              {"blend", "two_windows"}});
  } catch (const InversionError&) {
    design_error = std::current_exception();
  }
  const double design_cpu = thread_cpu_seconds() - cpu_start;
  row["design_cpu_s"] = design_cpu;
  const auto* preview =
      controller ? dynamic_cast<const PreviewPitchReference*>(&reference_of(*controller)) : nullptr;
  row["windows"] = preview ? json(preview->windows()) : json(nullptr);
  row["max_picard_iterations"] = preview ? json(preview->max_iterations()) : json(nullptr);
  row["window_cpu_s"] =
      preview ? json(design_cpu / static_cast<double>(preview->windows())) : json(nullptr);

  const auto plant = std::make_shared<const Plant>(flown_plant(scenario));
  const double trim_theta = trim_level_flight(plant->model(), design_airspeed_mps(scenario)).theta;
  for (const std::string& start : preview_starts()) {
    SimulationOptions options = simulation_options(scenario);
    State x0 = printed_state(scenario, context.design_model, 0.0);
    if (start == "exact" && controller) x0 = exact_initial_state(x0, reference_of(*controller));
    if (start == "early") {
      options.start_s = early_start_s(settings_);
      options.duration_s = scenario.duration_s - options.start_s;
      x0 = printed_state(scenario, context.design_model, options.start_s);
    }
    const SweepCase c{plant,
                      [&] {
                        if (!controller) std::rethrow_exception(design_error);
                        return controller;
                      },
                      x0, options, trim_theta};
    row["runs"][start] = to_json(ctol::run_and_classify(c));
  }
  return row;
}

std::string PreviewStudy::table(const std::vector<json>& rows) const {
  std::vector<std::string> header = {"scenario",     "kind",
                                     "preview_s",    "recompute_interval_s",
                                     "windows",      "max_picard_iterations",
                                     "window_cpu_s", "unstable_time_constant_s"};
  std::map<std::string, double> time_constant;  // 1/lu of each scenario's zero dynamics
  for (const Scenario& s : settings_.scenarios) {
    time_constant[s.name] =
        1.0 /
        InternalDynamics(design_model(s), s.command, design_airspeed_mps(s)).unstable_eigenvalue();
  }
  for (const std::string& s : preview_starts()) {
    header.push_back(s + "_class");
    header.push_back(s + "_max_total_error_m");
  }
  std::string text = study::csv_line(header);
  for (const json& row : rows) {
    std::vector<std::string> fields = {
        row.at("scenario").get<std::string>(),
        row.at("kind").get<std::string>(),
        study::csv_number(number_at(row, "preview_s")),
        study::csv_number(number_at(row, "recompute_interval_s")),
        study::csv_number(number_at(row, "windows")),
        study::csv_number(number_at(row, "max_picard_iterations")),
        study::csv_number(number_at(row, "window_cpu_s")),
        study::csv_number(time_constant.at(row.at("scenario").get<std::string>()))};
    for (const std::string& s : preview_starts()) {
      const json& run = row.at("runs").at(s);
      fields.push_back(run.at("class").get<std::string>());
      fields.push_back(study::csv_number(number_at(run, "max_total_error_m")));
    }
    text += study::csv_line(fields);
  }
  return text;
}

json PreviewStudy::summary(const std::vector<json>& rows) const {
  json document = {{"cases", rows.size()}, {"scenarios", json::array()}};
  for (const Scenario& scenario : settings_.scenarios) {
    const InternalDynamics dynamics(design_model(scenario), scenario.command,
                                    design_airspeed_mps(scenario));
    json entry = {{"scenario", scenario.name},
                  {"unstable_eigenvalue_per_s", dynamics.unstable_eigenvalue()},
                  {"unstable_time_constant_s", 1.0 / dynamics.unstable_eigenvalue()}};
    std::vector<double> tp;
    std::map<std::string, std::vector<double>> errors;
    std::map<std::string, double> noncausal;
    json cost = json::array();
    for (const json& row : rows) {
      if (row.at("scenario") != scenario.name) continue;
      const bool is_noncausal = row.at("kind") == "noncausal";
      if (!is_noncausal) {
        tp.push_back(number_at(row, "preview_s"));
        cost.push_back({{"preview_s", tp.back()},
                        {"windows", row.at("windows")},
                        {"window_cpu_s", row.at("window_cpu_s")}});
      }
      for (const std::string& s : preview_starts()) {
        const double e = error_of(row.at("runs").at(s));
        if (is_noncausal) {
          noncausal[s] = e;
        } else {
          errors[s].push_back(e);
        }
      }
    }
    if (tp.empty() || noncausal.empty()) continue;  // a shard without this scenario's rows
    for (const std::string& s : preview_starts()) {
      const json k = knee(tp, errors[s], noncausal[s]);
      entry["starts"][s] = {
          {"noncausal_max_total_error_m", number_or_null(noncausal[s])},
          {"knee_s", k},
          {"knee_in_time_constants",
           k.is_null() ? json(nullptr) : json(k.get<double>() * dynamics.unstable_eigenvalue())},
          {"decay_rate_per_s", decay_rate(tp, errors[s], noncausal[s])},
          {"first_within_10_percent_s", first_within_ten_percent(tp, errors[s], noncausal[s])},
          {"within_10_percent_s", within_ten_percent(tp, errors[s], noncausal[s])}};
    }
    json table = json::array();
    for (std::size_t i = 0; i <= tp.size(); ++i) {
      json line = {{"preview_s", i < tp.size() ? json(tp[i]) : json(nullptr)}};
      for (const std::string& s : preview_starts()) {
        line[s] = number_or_null(i < tp.size() ? errors[s][i] : noncausal[s]);
      }
      table.push_back(line);
    }
    entry["max_total_error_m"] = table;  // per Tp, the noncausal last (preview_s null)
    entry["window_cost"] = cost;
    document["scenarios"].push_back(entry);
  }
  return document;
}

std::string PreviewStudy::markdown(const json& summary) const {
  std::string text =
      "| scenario | start | noncausal error (m) | knee Tp (s) | knee x lambda_u | decay rate "
      "(1/s) | first within 10 % (s) | within 10 % from (s) |\n|---|---|---|---|---|---|---|---|\n";
  for (const json& entry : summary.at("scenarios")) {
    for (const std::string& s : preview_starts()) {
      const json& start = entry.at("starts").at(s);
      text += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} |\n",
                          entry.at("scenario").get<std::string>(), s,
                          number_text(start.at("noncausal_max_total_error_m"), "{:.4g}"),
                          number_text(start.at("knee_s"), "{:.3g}"),
                          number_text(start.at("knee_in_time_constants"), "{:.2f}"),
                          number_text(start.at("decay_rate_per_s"), "{:.3g}"),
                          number_text(start.at("first_within_10_percent_s"), "{:.3g}"),
                          number_text(start.at("within_10_percent_s"), "{:.3g}"));
    }
  }
  text +=
      "\n| scenario | Tp (s) | paper (m) | exact (m) | early (m) | windows | one window (ms) "
      "|\n|---|---|---|---|---|---|---|\n";
  for (const json& entry : summary.at("scenarios")) {
    const json& errors = entry.at("max_total_error_m");
    const json& cost = entry.at("window_cost");
    for (std::size_t i = 0; i < errors.size(); ++i) {
      const json& e = errors[i];
      const bool preview = i < cost.size();
      text += fmt::format(
          "| {} | {} | {} | {} | {} | {} | {} |\n", entry.at("scenario").get<std::string>(),
          preview ? fmt::format("{:.3g}", e.at("preview_s").get<double>()) : "noncausal",
          number_text(e.at("paper"), "{:.4g}"), number_text(e.at("exact"), "{:.4g}"),
          number_text(e.at("early"), "{:.4g}"),
          preview ? std::to_string(cost[i].at("windows").get<std::size_t>()) : "-",
          preview ? number_text(cost[i].at("window_cpu_s").is_null()
                                    ? json(nullptr)
                                    : json(1e3 * cost[i].at("window_cpu_s").get<double>()),
                                "{:.3g}")
                  : "-");
    }
  }
  return text;
}

}  // namespace ctol
