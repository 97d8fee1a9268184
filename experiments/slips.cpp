// `make slips` (docs/printed-equations.md): which printed slip made the paper's numbers? The
// controller, its trim theta*, the normal form and the feedforward theta*(t) of the stable
// inversion are built from the paper's equations as printed (every combination of the slips
// thrust_13, k2_13 and quadratic_14 of (13)-(14)), and flown against the derived model of eqs
// (6)-(10), for Fig 2 (feedback only, printed gains) and Fig 6 (feedforward + feedback, printed
// initial state). Each case also reports the LQR gains of its nominal system (24) with and without
// the slips of (24) (a42_sign, b_24). A run that fails is reported as such.
#include <algorithm>
#include <bit>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/simulation/simulation.hpp"
#include "experiment_common.hpp"

namespace {

using namespace ctol;
using nlohmann::json;

// The rule that picks the combination make check compares with the paper, fixed before the
// study was first run (paper_figures/paper_values.json, the slips_ rows): the Fig 6 max total
// error from the printed initial state nearest the paper's 0.12 m in |ln(e / 0.12 m)|; failed
// runs are not eligible; a tie goes to the earlier (fewer-slip) combination.
constexpr const char* kBestMatchRule = "fig6_log_ratio_to_0.12m";
constexpr double kPaperFig6ErrorM = 0.12;
constexpr double kPaperFig2ErrorM = 12.0;
// How many slipped cases the figure shows besides the derived one.
constexpr std::size_t kPlottedCases = 3;

// The 8 combinations of (thrust_13, k2_13, quadratic_14), fewer slips first.
std::vector<EquationSlips> combinations() {
  std::vector<EquationSlips> all;
  for (int count = 0; count <= 3; ++count) {
    for (int bits = 0; bits < 8; ++bits) {
      if (std::popcount(static_cast<unsigned>(bits)) != count) continue;
      EquationSlips s;
      s.thrust_13 = (bits & 1) != 0;
      s.k2_13 = (bits & 2) != 0;
      s.quadratic_14 = (bits & 4) != 0;
      all.push_back(s);
    }
  }
  return all;
}

json vector_json(const Eigen::Vector4d& k) {
  return {k[0], k[1], k[2], k[3]};
}

// The LQR gains (Q, R of the paper) of the nominal system (24) of `controller`, with and without
// the printed slips of (24).
json gain_variants(const ScaledModel& controller, double speed_mps) {
  json out;
  for (int variant = 0; variant < 4; ++variant) {
    ScaledModel m = controller;
    m.slips.a42_sign = (variant & 1) != 0;
    m.slips.b_24 = (variant & 2) != 0;
    std::string key = "lqr_k";
    if (m.slips.a42_sign) key += "_a42_sign";
    if (m.slips.b_24) key += "_b_24";
    try {
      out[key] = vector_json(lqr_k(nominal_system(m, speed_mps)));
    } catch (const Error& e) {
      out[key] = {{"error", e.what()}};
    }
  }
  return out;
}

// A run's summary; the failure, if any, stays in it (diverged_at_s, divergence_reason).
json run_json(const Plant& plant, const Controller& controller, const State& start,
              const SimulationOptions& options, double trim_theta, SimulationResult& result) {
  result = simulate_closed_loop(plant, controller, start, options);
  return to_json(summarize(result, plant, trim_theta));
}

// The controller's side of a case: the aircraft with the printed slips, tracking `command`.
Scenario slipped(const AircraftData& aircraft, const EquationSlips& slips,
                 std::shared_ptr<const Command> command, const char* figure) {
  Scenario scenario = scenario_in_code(figure, aircraft, "aircraft", std::move(command),
                                       SimulationOptions{}.duration_s);
  scenario.design_slips = slips;
  return scenario;
}

struct CaseResult {
  json entry;
  std::vector<std::pair<double, double>> fig6_error;  // (t, total error m), full runs only
};

// The two speeds of the cases: Fig 2's start, and both figures' command (the design speed).
constexpr double kSpeedBeforeMps = 100.0;
constexpr double kSpeedMps = 130.0;

// The controller's trim theta* at both speeds; a slip may leave no trim.
void record_trim_thetas(const ScaledModel& model, json& e) {
  try {
    e["trim_theta_rad"] = {{"V100", trim_level_flight(model, kSpeedBeforeMps).theta},
                           {"V130", trim_level_flight(model, kSpeedMps).theta}};
  } catch (const Error& err) {
    e["trim_theta_rad"] = {{"error", err.what()}};
  }
}

// The nominal system (24) at 130 m/s, or nothing when it has no trim: then no case is flown.
std::optional<NominalSystem> record_nominal_system(const ScaledModel& model, json& e) {
  std::optional<NominalSystem> nominal;
  try {
    nominal = nominal_system(model, kSpeedMps);
    e["nominal"] = to_json(*nominal);
    e["zero_dynamics_eigenvalues"] = e["nominal"]["zero_dynamics_eigenvalues"];
  } catch (const Error& err) {
    e["nominal"] = {{"error", err.what()}};
  }
  return nominal;
}

// Fig 2: the aircraft starts in its own level trim at 100 m/s; theta* is the controller's.
json fly_fig2(const AircraftData& aircraft, const Plant& plant, const EquationSlips& slips,
              const SimulationOptions& simulation, double trim_theta) {
  try {
    const auto command = std::make_shared<const NoeManeuver>(
        NoeParameters{.speed_mps = kSpeedMps, .speed_before_mps = kSpeedBeforeMps});
    const auto controller = registered_controller("feedback_only")
                                .make(design_context(slipped(aircraft, slips, command, "fig2")));
    SimulationResult result;
    return run_json(plant, *controller, trim_level_flight(plant.model(), kSpeedBeforeMps).state,
                    simulation, trim_theta, result);
  } catch (const Error& err) {
    return {{"error", err.what()}};
  }
}

// Fig 6: the feedforward theta*(t) of the slipped internal dynamics (41), printed start.
void fly_fig6(const AircraftData& aircraft, const Plant& plant, const ScaledModel& model,
              const SimulationOptions& simulation, double trim_theta, CaseResult& out) {
  json& e = out.entry;
  const double g = model.g;
  try {
    const auto command = std::make_shared<const NoeManeuver>(NoeParameters{});
    const InternalDynamics dynamics(model, command, kSpeedMps);
    BoundedSolution inversion = invert_picard(dynamics);
    experiments::check_inversion_health(inversion, inversion.history.back().residual_41);
    const auto feedforward = std::make_shared<const BoundedPitchReference>(std::move(inversion));
    const PitchReferencePoint eta_s0 = feedforward->at(0.0);
    e["fig6"]["theta_star_0_rad"] = eta_s0.theta;
    e["fig6"]["theta_star_dot_0_radps"] = eta_s0.theta_dot;
    const auto controller =
        registered_controller("feedforward_feedback")
            .make(design_context(slipped(aircraft, model.slips, command, "fig6"), feedforward));
    const State start = paper_initial_state(kSpeedMps, g);
    SimulationResult result;
    const json run = run_json(plant, *controller, start, simulation, trim_theta, result);
    e["fig6"].update(run);
    if (!result.failure) {
      for (const TrajectorySample& s : result.samples) {
        out.fig6_error.emplace_back(s.t, total_error_m(s, g));
      }
    }
    // From the controller's exact initial state (0, 0, 0, eta_s(0)): what is left is the
    // imperfect cancellation alone (with the derived equations, the integrator's error).
    const State exact = exact_initial_state(start, *feedforward);
    SimulationResult exact_result;
    e["fig6"]["exact_start"] =
        run_json(plant, *controller, exact, simulation, trim_theta, exact_result);
  } catch (const Error& err) {
    e["fig6"]["error"] = err.what();
  }
}

// One combination of the slips: its trims, nominal system and gains, then Fig 2 and Fig 6.
CaseResult run_case(const AircraftData& aircraft, const Plant& plant, const EquationSlips& slips,
                    const SimulationOptions& simulation) {
  CaseResult out;
  json& e = out.entry;
  ScaledModel model = scale(aircraft);
  model.slips = slips;
  e["slips"] = to_json(slips);
  e["label"] = describe(slips);
  record_trim_thetas(model, e);
  const std::optional<NominalSystem> nominal = record_nominal_system(model, e);
  e["gains"] = gain_variants(model, kSpeedMps);
  if (!nominal) {
    e["fig2"] = {{"error", "no nominal system (no controller trim at 130 m/s)"}};
    e["fig6"] = e["fig2"];
    return out;
  }
  e["fig2"] = fly_fig2(aircraft, plant, slips, simulation, nominal->trim.theta);
  fly_fig6(aircraft, plant, model, simulation, nominal->trim.theta, out);
  return out;
}

// The max total error of a finished run, or nothing (a run that failed or did not run).
std::optional<double> finished_error(const json& run) {
  if (run.contains("error") || !run.contains("failure_kind") || run["failure_kind"] != "ok") {
    return std::nullopt;
  }
  return run["max_total_error_m"].get<double>();
}

std::string error_cell(const json& run) {
  if (run.contains("error")) return "fails: " + run["error"].get<std::string>().substr(0, 60);
  if (run["failure_kind"] != "ok") {
    return fmt::format("fails at {:.2f} s ({})", run["diverged_at_s"].get<double>(),
                       run["failure_kind"].get<std::string>());
  }
  return fmt::format("{:.4g}", run["max_total_error_m"].get<double>());
}

std::string number_cell(const json& j, const char* key, const char* format = "{:.5g}") {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return "-";
  return fmt::format(fmt::runtime(format), j[key].get<double>());
}

std::string gains_cell(const json& gains) {
  if (gains.contains("error")) return "fails";
  return fmt::format("{:.4f}", fmt::join(gains.get<std::vector<double>>(), ", "));
}

std::string table_markdown(const json& cases) {
  std::string t =
      "| controller's slips | Fig 2 max error (m) | Fig 6 max error (m) | Fig 6 from eta_s(0) (m) "
      "| theta*(0) (rad) | theta*'(0) (rad/s) | trim theta 100 m/s | trim theta 130 m/s | "
      "zero-dynamics eigenvalues (1/s) |\n|---|---|---|---|---|---|---|---|---|\n";
  t += "| paper | 12 | 0.12 | 0 (result 1) | - | - | - | 0.0227 | -6.46, +6.60 (implied by the "
       "gains) |\n";
  for (const json& c : cases) {
    std::string eigen = "fails";
    if (c.contains("zero_dynamics_eigenvalues")) {
      eigen = fmt::format("{:.3f}, {:+.3f}", c["zero_dynamics_eigenvalues"][0].get<double>(),
                          c["zero_dynamics_eigenvalues"][1].get<double>());
    }
    const json exact =
        c["fig6"].contains("exact_start") ? c["fig6"]["exact_start"] : json{{"error", "not run"}};
    t += fmt::format("| {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
                     c["label"].get<std::string>(), error_cell(c["fig2"]), error_cell(c["fig6"]),
                     error_cell(exact), number_cell(c["fig6"], "theta_star_0_rad"),
                     number_cell(c["fig6"], "theta_star_dot_0_radps"),
                     number_cell(c["trim_theta_rad"], "V100"),
                     number_cell(c["trim_theta_rad"], "V130"), eigen);
  }
  t += "\nLQR gains [k1, k2, k3, k4] (Q = diag(0.5, 5, 1, 1), R = 0.1) of each case's nominal "
       "system (24), with and without the printed slips of (24); the paper prints "
       "[-2.2361, -12.2245, -51.9616, -8.6262].\n\n"
       "| controller's slips | a42, a43, a44, b4 | (24) as derived | a42_sign | b_24 | "
       "a42_sign, b_24 |\n|---|---|---|---|---|---|\n"
       "| paper (implied by the printed gains) | 3.349, 42.64, 0.140, -4.348 | "
       "-2.2361, -12.2245, -51.9616, -8.6262 | | | |\n";
  for (const json& c : cases) {
    const json& g = c["gains"];
    std::string row = "fails";
    if (c["nominal"].contains("A")) {
      const json& n = c["nominal"];
      row = fmt::format("{:.3f}, {:.2f}, {:.3f}, {:.3f}", n["A"][3][1].get<double>(),
                        n["A"][3][2].get<double>(), n["A"][3][3].get<double>(),
                        n["B"][3].get<double>());
    }
    t += fmt::format("| {} | {} | {} | {} | {} | {} |\n", c["label"].get<std::string>(), row,
                     gains_cell(g["lqr_k"]), gains_cell(g["lqr_k_a42_sign"]),
                     gains_cell(g["lqr_k_b_24"]), gains_cell(g["lqr_k_a42_sign_b_24"]));
  }
  return t;
}

// The best match by kBestMatchRule, or -1 when no Fig 6 run finished.
int best_match(const json& cases) {
  int best = -1;
  double best_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const std::optional<double> error = finished_error(cases[i]["fig6"]);
    if (!error || !(*error > 0.0)) continue;
    const double distance = std::abs(std::log(*error / kPaperFig6ErrorM));
    if (distance < best_distance) {
      best_distance = distance;
      best = static_cast<int>(i);
    }
  }
  return best;
}

json best_match_json(const json& c) {
  json b = {{"label", c["label"]}, {"slips", c["slips"]}};
  const std::optional<double> fig6 = finished_error(c["fig6"]);
  const std::optional<double> fig2 = finished_error(c["fig2"]);
  b["fig6_max_total_error_m"] = *fig6;
  b["fig6_log_ratio_to_paper"] = std::log(*fig6 / kPaperFig6ErrorM);
  b["fig2_max_total_error_m"] = fig2 ? json(*fig2) : json(nullptr);
  b["fig2_log_ratio_to_paper"] = fig2 ? json(std::log(*fig2 / kPaperFig2ErrorM)) : json(nullptr);
  const std::optional<double> exact =
      c["fig6"].contains("exact_start") ? finished_error(c["fig6"]["exact_start"]) : std::nullopt;
  b["fig6_exact_start_max_total_error_m"] = exact ? json(*exact) : json(nullptr);
  if (c.contains("zero_dynamics_eigenvalues")) {
    b["zero_dynamics_eigenvalues"] = c["zero_dynamics_eigenvalues"];
  }
  for (const auto& [key, value] : c["gains"].items()) b[key] = value;
  return b;
}

// A label as a CSV column name: "thrust_13,k2_13" -> "thrust_13 + k2_13".
std::string plus_separated(std::string label) {
  std::string out;
  for (char c : label) out += c == ',' ? std::string(" + ") : std::string(1, c);
  return out;
}

// The derived case and the kPlottedCases finished slipped cases nearest the paper's 0.12 m.
CsvTable error_curves(const json& cases, const std::vector<CaseResult>& results) {
  std::vector<std::size_t> chosen;
  if (!results[0].fig6_error.empty()) chosen.push_back(0);
  std::vector<std::pair<double, std::size_t>> ranked;
  for (std::size_t i = 1; i < results.size(); ++i) {
    const std::optional<double> error = finished_error(cases[i]["fig6"]);
    if (error && *error > 0.0 && !results[i].fig6_error.empty()) {
      ranked.emplace_back(std::abs(std::log(*error / kPaperFig6ErrorM)), i);
    }
  }
  std::sort(ranked.begin(), ranked.end());
  for (std::size_t j = 0; j < ranked.size() && j < kPlottedCases; ++j) {
    chosen.push_back(ranked[j].second);
  }
  std::vector<std::string> columns = {"t_s"};
  for (std::size_t i : chosen) {
    columns.push_back(fmt::format("{} ({:.3g} m)",
                                  plus_separated(cases[i]["label"].get<std::string>()),
                                  cases[i]["fig6"]["max_total_error_m"].get<double>()));
  }
  CsvTable table(columns);
  if (chosen.empty()) return table;
  const std::size_t rows = results[chosen[0]].fig6_error.size();
  for (std::size_t r = 0; r < rows; ++r) {
    std::vector<double> row = {results[chosen[0]].fig6_error[r].first};
    for (std::size_t i : chosen) {
      const auto& curve = results[i].fig6_error;
      row.push_back(r < curve.size() ? curve[r].second : std::nan(""));
    }
    table.add_row(row);
  }
  return table;
}

// The integrator of the study; a failing case stops and is a result of it.
SimulationOptions simulation_options(const std::string& integrator, double rtol, bool smoke) {
  SimulationOptions simulation;
  simulation.ode = experiments::integrator_of(integrator);
  simulation.ode.relative_tolerance = rtol;
  simulation.duration_s = smoke ? 2.0 : 120.0;
  simulation.stop_at_failure = true;  // a failing case is a result of the study
  return simulation;
}

// Every combination of the slips, fewer slips first, each reported on stderr as it runs.
std::vector<CaseResult> run_all_cases(const AircraftData& aircraft, const Plant& plant,
                                      const SimulationOptions& simulation) {
  const std::vector<EquationSlips> all = combinations();
  std::vector<CaseResult> results;
  for (std::size_t i = 0; i < all.size(); ++i) {
    fmt::print(stderr, "slips: [{}/{}] controller with {} ...\n", i + 1, all.size(),
               describe(all[i]));
    results.push_back(run_case(aircraft, plant, all[i], simulation));
    const json& c = results.back().entry;
    fmt::print(stderr, "slips: [{}/{}] {}: Fig 2 {} m, Fig 6 {} m\n", i + 1, all.size(),
               describe(all[i]), error_cell(c["fig2"]), error_cell(c["fig6"]));
  }
  return results;
}

// metrics.json: the plant, the integrator, both figures' starts and printed gains, every case,
// and the best match (when a Fig 6 run finished).
json metrics_document(const Plant& plant, const SimulationOptions& simulation, double rtol,
                      const std::string& integrator, const json& cases) {
  json document;
  document["model"] = to_json(plant.model());
  document["plant"] = "eqs (6)-(10) as derived, ideal actuators";
  document["duration_s"] = simulation.duration_s;
  document["ode_relative_tolerance"] = rtol;
  document["ode_integrator"] = integrator;
  const State fig2_start =
      state_to_si(trim_level_flight(plant.model(), 100.0).state, plant.model().g);
  document["fig2_initial_state_SI"] = std::vector<double>(fig2_start.data(), fig2_start.data() + 6);
  document["fig6_initial_state_SI"] = {0.0, 130.0, 0.0, 0.0, kPaperInitialPitchRad, 0.0};
  document["gains"] = {{"fig2", to_json(printed_gains_feedback_only())},
                       {"fig6", to_json(printed_gains_with_feedforward())}};
  document["cases"] = cases;
  document["best_match_rule"] = kBestMatchRule;
  const int best = best_match(cases);
  if (best >= 0) document["best_match"] = best_match_json(cases[static_cast<std::size_t>(best)]);
  return document;
}

// The table and the best match, on stdout.
void print_summary(const SimulationOptions& simulation, const std::string& table,
                   const json& document, const std::filesystem::path& out) {
  fmt::print(
      "slips: the printed equations on the controller side, derived eqs (6)-(10) as the "
      "plant, {} s\n{}",
      simulation.duration_s, table);
  if (document.contains("best_match")) {
    fmt::print("slips: nearest the paper's 0.12 m (Fig 6): {}\n",
               document["best_match"]["label"].get<std::string>());
  } else {
    fmt::print("slips: no Fig 6 run finished: no best match\n");
  }
  fmt::print("  wrote {}\n", out.string());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The paper's printed equations on the controller side, the true plant", "slips"};
  experiments::CommonOptions options;
  experiments::add_common_options(app, options, "slips");
  double rtol = 1e-10;
  experiments::add_number_option(app, "--rtol", rtol, "relative tolerance", 1e-14, 1e-3);
  std::string integrator = "cvode_adams";
  experiments::add_integrator_options(app, integrator);
  return experiments::run_experiment(argc, argv, app, [&] {
    ResultFolder folder(options.out, "slips");  // before the work: a bad --out fails at once
    const AircraftData aircraft = experiments::load_aircraft(options);
    const Plant plant(aircraft);  // eqs (6)-(10) as derived, ideal actuators: the paper's case
    const SimulationOptions simulation = simulation_options(integrator, rtol, options.smoke);
    const std::vector<CaseResult> results = run_all_cases(aircraft, plant, simulation);
    json cases = json::array();
    for (const CaseResult& result : results) cases.push_back(result.entry);
    const json document = metrics_document(plant, simulation, rtol, integrator, cases);
    check_numbers_sane(document, "metrics.json");
    const std::string table = table_markdown(cases);
    const CsvTable curves = error_curves(cases, results);
    check_numbers_sane(curves, "fig6_errors.csv");

    write_json(folder.file("metrics.json"), with_provenance(document));
    curves.write(folder.file("fig6_errors.csv"));
    write_file_atomically(folder.file("table.md"), table);
    folder.commit();

    print_summary(simulation, table, document, options.out);
  });
}
