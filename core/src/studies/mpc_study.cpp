#include "ctol/studies/mpc_study.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/cpu_time.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"
#include "study_common.hpp"

namespace ctol {
namespace {

using nlohmann::json;

const char* const kMpc = "nonlinear_mpc";
const char* const kPreview = "feedforward_feedback_preview";
// The limits whose margins the limited part tabulates: what the actuators can do.
const std::vector<std::string> kActuatorMargins = {"thrust_to_weight.min", "thrust_to_weight.max",
                                                   "elevator_deg.min", "elevator_deg.max"};

// One run flown and judged, as a row.
json flown_row(const Scenario& scenario, const std::string& controller, const json& parameters) {
  const double begin = thread_cpu_seconds();
  const Flight flight = fly(make_run(scenario, registered_controller(controller, parameters)));
  json row = {{"scenario", scenario.name},
              {"controller", controller},
              {"verdict", to_string(flight.evaluation.verdict)},
              {"message", flight.evaluation.message},
              {"cpu_s", thread_cpu_seconds() - begin}};
  double worst = std::numeric_limits<double>::quiet_NaN();
  double simulated = 0.0;
  if (flight.result) {
    worst = tracking_metrics(*flight.result).max_total_error_m;
    if (!flight.result->samples.empty()) simulated = flight.result->samples.back().t;
  }
  row["max_total_error_m"] = number_or_null(worst);
  row["simulated_s"] = simulated;
  json margins = json::object();
  for (const LimitMargin& m : flight.evaluation.margins) {
    margins[m.limit] = number_or_null(m.margin);
  }
  row["margins"] = margins;
  row["controller_statistics"] =
      flight.controller_statistics ? *flight.controller_statistics : json(nullptr);
  return row;
}

std::string text_or_dash(const json& value, const char* format) {
  if (value.is_null()) return "-";
  return fmt::format(fmt::runtime(format), value.get<double>());
}

}  // namespace

double mpc_horizon_s(const MpcStudySettings& s, std::size_t i) {
  const double ratio = s.horizon_max_s / s.horizon_min_s;
  return s.horizon_min_s *
         std::pow(ratio, static_cast<double>(i) / static_cast<double>(s.horizons - 1));
}

MpcStudy::MpcStudy(MpcStudySettings settings) : settings_(std::move(settings)) {
  const MpcStudySettings& s = settings_;
  if (s.horizons < 2 || s.horizons > 100) {
    throw InputError(fmt::format("mpc study: {} horizons, not 2-100", s.horizons));
  }
  if (!(s.horizon_min_s > 0.0 && s.horizon_min_s < s.horizon_max_s && s.horizon_max_s <= 20.0)) {
    throw InputError(fmt::format("mpc study: horizons {}-{} s, not within (0, 20] s increasing",
                                 s.horizon_min_s, s.horizon_max_s));
  }
  if (!(s.sample_s >= 0.01 && s.sample_s <= 2.0)) {
    throw InputError(fmt::format("mpc study: sample {} s, not 0.01-2 s", s.sample_s));
  }
}

json MpcStudy::settings() const {
  json limited = json::array();
  for (const Scenario& s : settings_.limited_scenarios) limited.push_back(to_json(s));
  return {{"horizon_scenario", to_json(settings_.horizon_scenario)},
          {"limited_scenarios", limited},
          {"controllers", settings_.controllers},
          {"horizons", settings_.horizons},
          {"horizon_min_s", settings_.horizon_min_s},
          {"horizon_max_s", settings_.horizon_max_s},
          {"sample_s", settings_.sample_s}};
}

std::size_t MpcStudy::case_count() const {
  return 2 * settings_.horizons + settings_.limited_scenarios.size() * settings_.controllers.size();
}

json MpcStudy::compute_row(std::size_t index) const {
  const std::size_t n = settings_.horizons;
  json row;
  if (index < 2 * n) {
    const double tp = mpc_horizon_s(settings_, index % n);
    const double ts = std::min(settings_.sample_s, tp);
    const bool mpc = index < n;
    const json parameters =
        mpc ? json{{"horizon_s", tp}, {"sample_s", ts}}
            : json{{"preview_s", tp}, {"blend", "two_windows"}};  // the whole preview
    row = flown_row(settings_.horizon_scenario, mpc ? kMpc : kPreview, parameters);
    row["part"] = "horizon";
    row["horizon_s"] = tp;
    row["sample_s"] = mpc ? json(ts) : json(nullptr);
  } else {
    const std::size_t c = settings_.controllers.size();
    const std::size_t k = index - 2 * n;
    row = flown_row(settings_.limited_scenarios.at(k / c), settings_.controllers.at(k % c),
                    json::object());
    row["part"] = "limited";
    row["horizon_s"] = nullptr;
    row["sample_s"] = nullptr;
  }
  row["index"] = index;
  return row;
}

std::string MpcStudy::table(const std::vector<json>& rows) const {
  std::vector<std::string> header = {"index",     "part",       "scenario", "controller",
                                     "horizon_s", "sample_s",   "verdict",  "max_total_error_m",
                                     "cpu_s",     "simulated_s"};
  for (const std::string& m : kActuatorMargins) header.push_back(m);
  for (const char* s :
       {"solve_cpu_mean_s", "solve_cpu_p99_s", "solve_cpu_max_s", "iterations_mean", "fallbacks"}) {
    header.push_back(s);
  }
  std::string text = study::csv_line(header);
  const auto field = [](const json& v) {
    return v.is_number() ? study::csv_number(v.get<double>()) : std::string("nan");
  };
  for (const json& r : rows) {
    std::vector<std::string> line = {std::to_string(r.at("index").get<std::size_t>()),
                                     r.at("part").get<std::string>(),
                                     r.at("scenario").get<std::string>(),
                                     r.at("controller").get<std::string>(),
                                     field(r.at("horizon_s")),
                                     field(r.at("sample_s")),
                                     r.at("verdict").get<std::string>(),
                                     field(r.at("max_total_error_m")),
                                     field(r.at("cpu_s")),
                                     field(r.at("simulated_s"))};
    for (const std::string& m : kActuatorMargins)
      line.push_back(field(r.at("margins").value(m, json())));
    const json& stats = r.at("controller_statistics");
    for (const char* s : {"solve_cpu_mean_s", "solve_cpu_p99_s", "solve_cpu_max_s",
                          "iterations_mean", "fallbacks"}) {
      line.push_back(stats.is_null() ? "nan" : field(stats.at(s)));
    }
    text += study::csv_line(line);
  }
  return text;
}

json MpcStudy::summary(const std::vector<json>& rows) const {
  const std::size_t n = settings_.horizons;
  json horizons = json::array(), limited = json::array();
  std::vector<const json*> mpc(n, nullptr), preview(n, nullptr);
  for (const json& r : rows) {
    const std::size_t i = r.at("index").get<std::size_t>();
    if (i < n)
      mpc[i] = &r;
    else if (i < 2 * n)
      preview[i - n] = &r;
    else
      limited.push_back(r);
  }
  bool within_twice = true;
  for (std::size_t i = 0; i < n; ++i) {
    if (mpc[i] == nullptr || preview[i] == nullptr) continue;  // a shard's rows
    const json& m = *mpc[i];
    const json& stats = m.at("controller_statistics");
    json entry = {{"horizon_s", m.at("horizon_s")},
                  {"sample_s", m.at("sample_s")},
                  {"mpc_verdict", m.at("verdict")},
                  {"mpc_max_total_error_m", m.at("max_total_error_m")},
                  {"preview_max_total_error_m", preview[i]->at("max_total_error_m")},
                  {"statistics", stats}};
    const json& e_mpc = m.at("max_total_error_m");
    const json& e_preview = preview[i]->at("max_total_error_m");
    entry["error_ratio"] = e_mpc.is_number() && e_preview.is_number() && e_preview.get<double>() > 0
                               ? json(e_mpc.get<double>() / e_preview.get<double>())
                               : json(nullptr);
    const double simulated = m.at("simulated_s").get<double>();
    entry["real_time_factor"] = !stats.is_null() && simulated > 0.0
                                    ? json(stats.at("solve_cpu_total_s").get<double>() / simulated)
                                    : json(nullptr);
    if (m.at("horizon_s").get<double>() >= 1.5) {
      within_twice = within_twice && entry["error_ratio"].is_number() &&
                     entry["error_ratio"].get<double>() <= 2.0;
    }
    horizons.push_back(entry);
  }
  return {{"horizons", horizons},
          {"limited", limited},
          {"mpc_within_twice_preview_from_1_5_s", within_twice}};
}

std::string MpcStudy::markdown(const json& summary) const {
  std::string text =
      "| Tp (s) | Ts (s) | MPC error (m) | preview error (m) | ratio | solve mean (ms) | solve "
      "p99 (ms) | solve max (ms) | iterations | fallbacks | real-time factor |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const json& h : summary.at("horizons")) {
    const json& s = h.at("statistics");
    const auto ms = [&](const char* key) {
      return s.is_null() ? std::string("-") : fmt::format("{:.3g}", 1e3 * s.at(key).get<double>());
    };
    text += fmt::format(
        "| {:.3g} | {:.3g} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
        h.at("horizon_s").get<double>(), h.at("sample_s").get<double>(),
        text_or_dash(h.at("mpc_max_total_error_m"), "{:.4g}"),
        text_or_dash(h.at("preview_max_total_error_m"), "{:.4g}"),
        text_or_dash(h.at("error_ratio"), "{:.3g}"), ms("solve_cpu_mean_s"), ms("solve_cpu_p99_s"),
        ms("solve_cpu_max_s"),
        s.is_null() ? "-" : fmt::format("{:.3g}", s.at("iterations_mean").get<double>()),
        s.is_null() ? "-" : fmt::format("{}", s.at("fallbacks").get<long>()),
        text_or_dash(h.at("real_time_factor"), "{:.3g}"));
  }
  text +=
      "\n| scenario | controller | verdict | max error (m) | thrust min margin | thrust max "
      "margin | elevator min margin (deg) | elevator max margin (deg) | CPU (s) |\n"
      "|---|---|---|---|---|---|---|---|---|\n";
  for (const json& r : summary.at("limited")) {
    std::string line =
        fmt::format("| {} | {} | {} | {} |", r.at("scenario").get<std::string>(),
                    r.at("controller").get<std::string>(), r.at("verdict").get<std::string>(),
                    text_or_dash(r.at("max_total_error_m"), "{:.4g}"));
    for (const std::string& m : kActuatorMargins) {
      line += fmt::format(" {} |", text_or_dash(r.at("margins").value(m, json()), "{:.3g}"));
    }
    text += line + fmt::format(" {:.3g} |\n", r.at("cpu_s").get<double>());
  }
  return text;
}

std::vector<std::pair<std::string, std::string>> MpcStudy::extra_files(
    const std::vector<json>& rows) const {
  return {{"table.md", markdown(summary(rows))}};
}

}  // namespace ctol
