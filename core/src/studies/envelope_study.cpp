#include "ctol/studies/envelope_study.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/controllers/feedforward_reference.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/integrator_registry.hpp"
#include "study_common.hpp"

namespace ctol {

using nlohmann::json;

namespace {

using study::kNaN;

void check(const EnvelopeSettings& s) {
  if (s.heights < 1 || s.durations < 1) throw InputError("envelope: the grid needs 1 x 1 cells");
  if (s.heights > kMaxStudyCases || s.durations > kMaxStudyCases ||
      s.heights * s.durations > kMaxStudyCases) {
    throw InputError(
        fmt::format("envelope: a grid of {} x {} cells is more than a study may have "
                    "({})",
                    s.heights, s.durations, kMaxStudyCases));
  }
  if (!(s.height_min_m > 0.0) || !(s.height_max_m >= s.height_min_m) ||
      !(s.height_max_m <= kMaxHeightM)) {
    throw InputError(
        fmt::format("envelope: heights need 0 < {} <= {} m", s.height_min_m, s.height_max_m));
  }
  if (!(s.duration_min_s > 0.0) || !(s.duration_max_s >= s.duration_min_s) ||
      !(s.duration_max_s <= kMaxDurationS)) {
    throw InputError(
        fmt::format("envelope: durations need 0 < {} <= {} s", s.duration_min_s, s.duration_max_s));
  }
  if (!(s.speed_mps > 0.0) || !(s.tail_s >= 0.0) || !(s.tail_s <= kMaxDurationS)) {
    throw InputError("envelope: the speed must be positive and the tail not negative");
  }
  validate(s.limits);
  study_integrator(s.integrator, false);  // a known setting
  inversion_method_from_string(s.inversion);
}

double log_spaced(double low, double high, std::size_t i, std::size_t n) {
  if (n == 1 || i == 0) return low;
  if (i + 1 == n) return high;
  const double f = static_cast<double>(i) / static_cast<double>(n - 1);
  return std::exp(std::log(low) + f * (std::log(high) - std::log(low)));
}

// update_k / update_(k-1) for k >= 2: the largest and the last (NaN with fewer than two).
std::pair<double, double> contraction(const std::vector<double>& updates) {
  double largest = kNaN, last = kNaN;
  for (std::size_t k = 1; k < updates.size(); ++k) {
    last = updates[k] / updates[k - 1];
    largest = std::isnan(largest) ? last : std::max(largest, last);
  }
  return {largest, last};
}

// Why Picard stopped, as the envelope names it: out of iterations while still contracting,
// updates growing, or an iterate where the transform (13)-(14) has no solution (F undefined).
const char* picard_failure(const InversionError* error) {
  if (error == nullptr) return "none";
  switch (error->reason()) {
    case InversionFailure::out_of_iterations:
      return "max_iterations";
    case InversionFailure::growing:
      return "growing";
    case InversionFailure::outside_domain:
      return "transform";
    case InversionFailure::not_finite:
      return "not_finite";
    default:
      return "other";
  }
}

json inversion_entry(const char* run_class, const std::vector<double>& updates,
                     const InversionError* error) {
  const auto [largest, last] = contraction(updates);
  return {{"class", run_class},
          {"failure", picard_failure(error)},
          {"iterations", updates.empty() ? json(nullptr) : json(updates.size())},
          {"final_update_rad", number_or_null(updates.empty() ? kNaN : updates.back())},
          {"contraction_max", number_or_null(largest)},
          {"contraction_last", number_or_null(last)},
          {"message", error == nullptr ? "" : error->what()}};
}

std::vector<double> updates_of(const BoundedSolution& solution) {
  std::vector<double> updates;
  for (const InversionIteration& h : solution.history) updates.push_back(h.update_rad);
  return updates;
}

// The boundary along one axis: cells sorted by the coordinate that grows harder (height up,
// duration down); the last coordinate before the first cell that is not ok, or null.
json boundary(std::vector<std::pair<double, bool>> cells, bool harder_when_larger) {
  std::sort(cells.begin(), cells.end(), [&](const auto& a, const auto& b) {
    return harder_when_larger ? a.first < b.first : a.first > b.first;
  });
  json edge = nullptr;
  for (const auto& [coordinate, ok] : cells) {
    if (!ok) break;
    edge = coordinate;
  }
  return edge;
}

// The feedforward a cell's feedforward runs fly, and the error they report where there is none.
struct CellFeedforward {
  std::shared_ptr<const BoundedPitchReference> reference;
  std::optional<InversionError> error;
};

// Picard, the paper's method, runs in every cell: the row's "picard".
CellFeedforward invert_by_picard(const ScaledModel& design,
                                 const std::shared_ptr<const NoeManeuver>& command, double v,
                                 json& row) {
  // One inversion per cell; the residual of (41) is a diagnostic the envelope does not need.
  InversionOptions inversion;
  inversion.compute_residual = false;
  CellFeedforward feedforward;
  try {
    feedforward.reference = feedforward_reference(design, command, v, inversion);
    row["picard"] = inversion_entry("ok", updates_of(feedforward.reference->solution()), nullptr);
  } catch (const InversionError& e) {
    feedforward.error = e;
    row["picard"] = inversion_entry("inversion_failed", e.updates_rad(), &e);
  }
  return feedforward;
}

// Collocation runs where Picard failed or where the settings fly its solution: the row's
// "collocation", and the feedforward it supplies (or its error) when the settings say so.
void invert_by_collocation(const ScaledModel& design,
                           const std::shared_ptr<const NoeManeuver>& command, double v,
                           InversionMethod flown, CellFeedforward& feedforward, json& row) {
  if (feedforward.reference && flown != InversionMethod::collocation) {
    row["collocation"] = {{"class", "not_run"}, {"iterations", nullptr}, {"message", ""}};
    return;
  }
  try {
    BoundedSolution s = invert_collocation(InternalDynamics(design, command, v));
    row["collocation"] = {{"class", "ok"}, {"iterations", s.history.size()}, {"message", ""}};
    // The feedforward runs fly collocation's solution when the settings say so.
    if (flown != InversionMethod::picard) {
      feedforward.reference = std::make_shared<const BoundedPitchReference>(std::move(s));
    }
  } catch (const InversionError& e) {
    if (flown == InversionMethod::collocation) feedforward.reference.reset();
    if (flown != InversionMethod::picard) feedforward.error = e;
    const std::vector<double>& updates = e.updates_rad();
    row["collocation"] = {{"class", "inversion_failed"},
                          {"iterations", updates.empty() ? json(nullptr) : json(updates.size())},
                          {"message", e.what()}};
  }
}

// What every cell flies with: the design model, both plants and the level trim.
struct CellPlants {
  const ScaledModel& design;
  const std::shared_ptr<const Plant>& ideal;
  const std::shared_ptr<const Plant>& limited;
  const TrimPoint& trim;
};

// The row's "runs": each controller on the ideal plant, then on the limited one (envelope_runs'
// order); a limited run that no limit touches is the ideal one (run_ideal_and_limited).
json fly_cell(const EnvelopeSettings& settings, const CellPlants& plants,
              const std::shared_ptr<const NoeManeuver>& command, double duration,
              const CellFeedforward& feedforward) {
  SimulationOptions options;
  options.duration_s = duration + settings.tail_s;

  // The cell's scenario: what its controllers are designed in.
  const Scenario cell =
      scenario_in_code("envelope", settings.aircraft, "aircraft", command, options.duration_s);
  const auto feedback_only = [&]() -> std::shared_ptr<const Controller> {
    return registered_controller("feedback_only").make(design_context(cell));
  };
  const auto with_feedforward = [&]() -> std::shared_ptr<const Controller> {
    if (!feedforward.reference) throw *feedforward.error;
    return registered_controller("feedforward_feedback")
        .make(design_context(cell, feedforward.reference));
  };
  json runs;
  for (const bool with_ff : {false, true}) {
    options.ode = study_integrator(settings.integrator, with_ff);
    const SweepCase c{plants.ideal,
                      with_ff ? std::function(with_feedforward) : std::function(feedback_only),
                      plants.trim.state, options, plants.trim.theta};
    const auto [on_ideal, on_limited] = run_ideal_and_limited(c, plants.limited);
    const std::size_t first = with_ff ? 2 : 0;
    runs[envelope_runs()[first]] = to_json(on_ideal);
    runs[envelope_runs()[first + 1]] = to_json(on_limited);
  }
  return runs;
}

// Cells (coordinate, ok) per column and per duration or height.
using CellsByAxis = std::map<std::string, std::map<double, std::vector<std::pair<double, bool>>>>;

// What the summary gathers over the rows.
struct EnvelopeTally {
  CellsByAxis by_duration, by_height;
  std::map<std::string, std::vector<std::string>> classes;
  std::map<std::string, std::pair<double, double>> error_range;  // of the ok cells, per run
};

// What the summary reads of a row before anything else: its cell and which inversions converged.
struct CellInversions {
  double height_m, duration_s;
  bool picard, collocation;
};

CellInversions cell_inversions(const json& row) {
  const double h = row.at("height_m").get<double>(), t = row.at("duration_s").get<double>();
  const bool picard = row.at("picard").at("class") == "ok";
  const bool collocation = row.at("collocation").at("class") == "ok";
  return {h, t, picard, collocation};
}

// One row's inversion outcome into the counts: Picard's, and collocation's where Picard failed.
void count_inversions(json& inversions, const json& row, const CellInversions& cell) {
  const bool picard = cell.picard;
  inversions[picard ? "picard_converged" : "picard_failed"] =
      inversions[picard ? "picard_converged" : "picard_failed"].get<int>() + 1;
  if (!picard) {
    const std::string why = "picard_failed_" + row.at("picard").at("failure").get<std::string>();
    inversions[why] = inversions.value(why, 0) + 1;
    const char* key = cell.collocation ? "collocation_converged_where_picard_failed"
                                       : "collocation_failed_where_picard_failed";
    inversions[key] = inversions[key].get<int>() + 1;
  }
}

// One row into the tally: for each column whether its cell is ok, and each run's class and error.
void tally_row(EnvelopeTally& tally, const json& row, const CellInversions& cell,
               const std::vector<std::string>& columns) {
  const double h = cell.height_m, t = cell.duration_s;
  for (const std::string& column : columns) {
    bool ok = false;
    if (column == "picard") {
      ok = cell.picard;
    } else if (column == "inversion") {
      ok = cell.picard || cell.collocation;
    } else {
      const json& run = row.at("runs").at(column);
      const std::string run_class = run.at("class").get<std::string>();
      tally.classes[column].push_back(run_class);
      ok = run_class == "ok";
      if (ok) {
        const double e = number_at(run, "max_total_error_m");
        auto [it, fresh] = tally.error_range.try_emplace(column, e, e);
        if (!fresh) it->second = {std::min(it->second.first, e), std::max(it->second.second, e)};
      }
    }
    tally.by_duration[column][t].emplace_back(h, ok);
    tally.by_height[column][h].emplace_back(t, ok);
  }
}

// Per run: its cells per class, and the error range of its ok cells (null without any).
void add_run_classes_and_errors(json& document, EnvelopeTally& tally) {
  for (const std::string& run : envelope_runs()) {
    document["classes"][run] = study::class_counts(tally.classes[run], flown_run_classes());
    const auto it = tally.error_range.find(run);
    document["ok_max_total_error_m"][run] =
        it == tally.error_range.end()
            ? json(nullptr)
            : json({{"min", it->second.first}, {"max", it->second.second}});
  }
}

// Per value along one axis (named `axis`): every column's boundary along the other.
json boundaries(CellsByAxis& cells, const std::vector<std::string>& columns, const char* axis,
                bool harder_when_larger) {
  json entries = json::array();
  for (const auto& [value, first_cells] : cells[columns.front()]) {
    json entry = {{axis, value}};
    for (const std::string& c : columns) entry[c] = boundary(cells[c][value], harder_when_larger);
    entries.push_back(entry);
  }
  return entries;
}

}  // namespace

EnvelopeSettings envelope_smoke_settings() {
  EnvelopeSettings s;
  s.heights = s.durations = 2;
  s.height_min_m = 50.0;
  s.height_max_m = 100.0;
  s.duration_min_s = 20.0;
  s.duration_max_s = 30.0;
  s.tail_s = 5.0;
  return s;
}

std::pair<std::size_t, std::size_t> parse_grid(std::string_view text) {
  const auto x = text.find('x');
  if (x == std::string_view::npos) {
    throw InputError(fmt::format(
        "grid '{}': expected HxT with integers >= 1 (heights x durations, e.g. 24x24)", text));
  }
  try {
    const std::uint64_t h = parse_count(text.substr(0, x), 1, kMaxStudyCases, "heights");
    const std::uint64_t t = parse_count(text.substr(x + 1), 1, kMaxStudyCases, "durations");
    if (h * t > kMaxStudyCases) {  // both <= 1e9: the product fits in 64 bits
      throw InputError(
          fmt::format("{} cells, more than a study may have ({})", h * t, kMaxStudyCases));
    }
    return {static_cast<std::size_t>(h), static_cast<std::size_t>(t)};
  } catch (const InputError& e) {
    throw InputError(
        fmt::format("grid '{}': {} (heights x durations, e.g. 24x24)", text, e.what()));
  }
}

double envelope_height_m(const EnvelopeSettings& s, std::size_t i) {
  return log_spaced(s.height_min_m, s.height_max_m, i, s.heights);
}

double envelope_duration_s(const EnvelopeSettings& s, std::size_t j) {
  return log_spaced(s.duration_min_s, s.duration_max_s, j, s.durations);
}

json to_json(const EnvelopeSettings& s) {
  json j = {{"grid", {{"heights", s.heights}, {"durations", s.durations}}},
            {"spacing", "log"},
            {"height_m", {s.height_min_m, s.height_max_m}},
            {"duration_s", {s.duration_min_s, s.duration_max_s}},
            {"speed_mps", s.speed_mps},
            {"tail_s", s.tail_s},
            {"aircraft", to_json(s.aircraft)},
            {"actuator_limits", study::limits_to_json(s.limits)},
            {"integrator", s.integrator},
            {"row_format", 1}};
  // Absent for the paper's Picard: the settings (and the fingerprint) of a Picard run stay as
  // they are.
  if (s.inversion != "picard") j["inversion"] = s.inversion;
  return j;
}

EnvelopeSettings envelope_settings_from_json(const json& j) {
  try {
    EnvelopeSettings s;
    s.heights = j.at("grid").at("heights").get<std::size_t>();
    s.durations = j.at("grid").at("durations").get<std::size_t>();
    s.height_min_m = j.at("height_m").at(0).get<double>();
    s.height_max_m = j.at("height_m").at(1).get<double>();
    s.duration_min_s = j.at("duration_s").at(0).get<double>();
    s.duration_max_s = j.at("duration_s").at(1).get<double>();
    s.speed_mps = j.at("speed_mps").get<double>();
    s.tail_s = j.at("tail_s").get<double>();
    s.aircraft = aircraft_from_json(j.at("aircraft"), "envelope settings: aircraft");
    s.limits = study::limits_from_json(j.at("actuator_limits"));
    s.integrator = j.at("integrator").get<std::string>();
    s.inversion = j.value("inversion", std::string("picard"));
    if (j.at("row_format").get<int>() != 1) throw InputError("envelope: unknown row format");
    check(s);
    return s;
  } catch (const json::exception& e) {
    throw InputError(fmt::format("envelope settings: {}", e.what()));
  }
}

const std::vector<std::string>& envelope_runs() {
  static const std::vector<std::string> runs = {"feedback_only_ideal", "feedback_only_limited",
                                                "feedforward_feedback_ideal",
                                                "feedforward_feedback_limited"};
  return runs;
}

EnvelopeStudy::EnvelopeStudy(EnvelopeSettings settings) : settings_(std::move(settings)) {
  check(settings_);
  design_ = scale(settings_.aircraft);
  ideal_ = std::make_shared<const Plant>(settings_.aircraft,
                                         Actuators{ActuatorMode::ideal, settings_.limits, false});
  limited_ = std::make_shared<const Plant>(
      settings_.aircraft, Actuators{ActuatorMode::limited, settings_.limits, false});
  trim_ = trim_level_flight(ideal_->model(), settings_.speed_mps);
}

json EnvelopeStudy::settings() const {
  return to_json(settings_);
}

std::size_t EnvelopeStudy::case_count() const {
  return settings_.heights * settings_.durations;
}

json EnvelopeStudy::compute_row(std::size_t index) const {
  if (index >= case_count()) throw InputError(fmt::format("envelope: no case {}", index));
  const double height = envelope_height_m(settings_, index % settings_.heights);
  const double duration = envelope_duration_s(settings_, index / settings_.heights);
  const double v = settings_.speed_mps;
  const auto command = std::make_shared<const NoeManeuver>(NoeParameters{
      .speed_mps = v, .height_m = height, .duration_s = duration, .speed_before_mps = v});
  json row = {{"index", index}, {"height_m", height}, {"duration_s", duration}};
  CellFeedforward feedforward = invert_by_picard(design_, command, v, row);
  invert_by_collocation(design_, command, v, inversion_method_from_string(settings_.inversion),
                        feedforward, row);
  const CellPlants plants{design_, ideal_, limited_, trim_};
  row["runs"] = fly_cell(settings_, plants, command, duration, feedforward);
  return row;
}

std::string EnvelopeStudy::table(const std::vector<json>& rows) const {
  std::vector<std::string> header = {"index",
                                     "height_m",
                                     "duration_s",
                                     "picard_class",
                                     "picard_failure",
                                     "picard_iterations",
                                     "picard_final_update_rad",
                                     "picard_contraction_max",
                                     "picard_contraction_last",
                                     "collocation_class",
                                     "collocation_iterations"};
  for (const std::string& run : envelope_runs()) study::add_run_columns(header, run);
  std::string text = study::csv_line(header);
  for (const json& row : rows) {
    const json& p = row.at("picard");
    const json& c = row.at("collocation");
    std::vector<std::string> fields = {std::to_string(row.at("index").get<std::size_t>()),
                                       study::csv_number(row.at("height_m").get<double>()),
                                       study::csv_number(row.at("duration_s").get<double>()),
                                       p.at("class").get<std::string>(),
                                       p.at("failure").get<std::string>(),
                                       study::csv_number(number_at(p, "iterations")),
                                       study::csv_number(number_at(p, "final_update_rad")),
                                       study::csv_number(number_at(p, "contraction_max")),
                                       study::csv_number(number_at(p, "contraction_last")),
                                       c.at("class").get<std::string>(),
                                       study::csv_number(number_at(c, "iterations"))};
    for (const std::string& run : envelope_runs()) {
      study::add_run_fields(fields, row.at("runs").at(run));
    }
    text += study::csv_line(fields);
  }
  return text;
}

json EnvelopeStudy::summary(const std::vector<json>& rows) const {
  // Per run (and for the inversions): which cells are ok, by duration and by height.
  std::vector<std::string> columns = envelope_runs();
  columns.push_back("picard");
  columns.push_back("inversion");  // Picard, or collocation where Picard failed
  EnvelopeTally tally;
  json inversions = {{"picard_converged", 0},
                     {"picard_failed", 0},
                     {"collocation_converged_where_picard_failed", 0},
                     {"collocation_failed_where_picard_failed", 0}};
  for (const json& row : rows) {
    const CellInversions cell = cell_inversions(row);
    count_inversions(inversions, row, cell);
    tally_row(tally, row, cell, columns);
  }
  json document = {{"cells", rows.size()}, {"inversions", inversions}};
  add_run_classes_and_errors(document, tally);
  document["largest_ok_height_m_per_duration"] =
      boundaries(tally.by_duration, columns, "duration_s", true);
  document["shortest_ok_duration_s_per_height"] =
      boundaries(tally.by_height, columns, "height_m", false);
  return document;
}

}  // namespace ctol
