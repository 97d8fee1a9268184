// `make fig5`: the bounded solution theta*(t) of the internal dynamics (41)-(42) along the NOE
// command, by noncausal stable inversion (Picard, Devasia-Chen-Paden), with the pre- and
// post-actuation outside [0, 120] s.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/inversion/collocation_inversion.hpp"
#include "ctol/inversion/stable_inversion.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "ctol/scenario/scenario.hpp"
#include "experiment_common.hpp"

namespace {

// Picard and collocation must agree to 10 x the Picard tolerance (Picard stops on its update,
// which bounds its distance to the fixed point) plus 1e-3 of the excursion of theta* from trim:
// the two discretisations (exponential quadrature, Hermite-Simpson) differ by at most 6e-5 of it
// at the coarsest step 0.1 s or the loosest tolerance 1e-3 rad. The default run agrees to
// 2.4e-11 rad, 5e-10 of its excursion.
constexpr double kAgreementPerTolerance = 10.0;
constexpr double kAgreementPerExcursion = 1e-3;

double excursion_from_trim(const ctol::BoundedSolution& solution) {
  double excursion = 0.0;
  for (double theta : solution.theta) {
    excursion = std::max(excursion, std::abs(theta - solution.trim_theta));
  }
  return excursion;
}

using namespace ctol;
using nlohmann::json;

struct Fig5Options {
  experiments::CommonOptions common;
  NoeParameters noe;
  InversionOptions inversion;
  std::string slips = "none";
};

void add_options(CLI::App& app, Fig5Options& o) {
  experiments::add_common_options(app, o.common, "fig5");
  experiments::add_noe_options(app, o.noe);
  experiments::add_number_option(app, "--speed", o.noe.speed_mps, "commanded speed, m/s", 10, 400);
  experiments::add_number_option(app, "--step", o.inversion.step_s, "grid step, s", 1e-4, 0.1);
  experiments::add_number_option(app, "--tolerance", o.inversion.tolerance_rad,
                                 "Picard stop on the update, rad", 1e-14, 1e-3);
  experiments::add_slips_option(app, o.slips);
}

double max_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double difference = 0.0;
  for (std::size_t i = 0; i < a.size() && i < b.size(); ++i) {
    difference = std::max(difference, std::abs(a[i] - b[i]));
  }
  return difference;
}

// Pre- and post-actuation: how long before t = 0 and after the manoeuvre theta* leaves trim by
// more than `threshold`.
struct Actuation {
  double pre_s = 0.0, post_s = 0.0;
};

Actuation actuation_outside(const BoundedSolution& solution, double duration_s, double threshold) {
  Actuation a;
  const std::vector<double>& t = solution.grid.t;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (std::abs(solution.theta[i] - solution.trim_theta) > threshold) {
      if (t[i] < 0.0) a.pre_s = std::max(a.pre_s, -t[i]);
      if (t[i] > duration_s) a.post_s = std::max(a.post_s, t[i] - duration_s);
    }
  }
  return a;
}

CsvTable theta_star_table(const ScaledModel& model, const Command& command,
                          const BoundedSolution& solution, std::size_t stride) {
  CsvTable table({"t_s", "theta_star_rad", "theta_star_dot_radps", "theta_star_ddot_radps2",
                  "ux_star", "zc_m", "zc_ddot_mps2"});
  const std::vector<double>& t = solution.grid.t;
  for (std::size_t i = 0; i < t.size(); i += stride) {
    const CommandPoint c = command.at(t[i]);
    const Controls u = exact_tracking_controls(model, c, solution.theta[i], solution.theta_dot[i]);
    table.add_row({t[i], solution.theta[i], solution.theta_dot[i], solution.theta_ddot_right[i],
                   u.u_x, c.z, c.z_ddot});
  }
  return table;
}

// The iteration history and the range of theta*.
void add_solution_shape(json& document, const BoundedSolution& solution) {
  document["history"] = json::array();
  for (const InversionIteration& it : solution.history) document["history"].push_back(to_json(it));
  double theta_min = solution.theta.front(), theta_max = theta_min;
  for (double value : solution.theta) {
    theta_min = std::min(theta_min, value);
    theta_max = std::max(theta_max, value);
  }
  document["theta_star_range_rad"] = {theta_min, theta_max};
}

void print_summary(const json& d, const NoeParameters& noe, const std::filesystem::path& out) {
  fmt::print("fig5: stable inversion of the NOE command ({} m, {} s, {} m/s)\n", noe.height_m,
             noe.duration_s, noe.speed_mps);
  fmt::print("  {} Picard iterations, final update {:.3g} rad, residual of (41) {:.3g} rad/s^2\n",
             d["iterations"].get<std::size_t>(), d["final_update"].get<double>(),
             d["residual_41"].get<double>());
  fmt::print(
      "  Newton collocation: {} iterations, max |theta_Picard - theta_collocation| {:.2g} rad\n",
      d["collocation_iterations"].get<std::size_t>(),
      d["picard_minus_collocation_max_rad"].get<double>());
  fmt::print("  theta*(0) = {:.6f} rad (trim {:.6f}), theta*'(0) = {:.6f} rad/s\n",
             d["theta_star_0_rad"].get<double>(), d["trim_theta_rad"].get<double>(),
             d["theta_star_dot_0_radps"].get<double>());
  fmt::print("  pre-actuation {:.2f} s, post-actuation {:.2f} s (|theta* - trim| > 1e-6 rad)\n",
             d["pre_actuation_s"].get<double>(), d["post_actuation_s"].get<double>());
  fmt::print("  wrote {}\n", out.string());
}

// The NOE command at a constant speed, on the aircraft of the options.
Scenario fig5_scenario(const Fig5Options& o) {
  Scenario scenario =
      scenario_in_code("fig5", experiments::load_aircraft(o.common),
                       o.common.aircraft_file.empty() ? "dc8" : o.common.aircraft_file,
                       std::make_shared<const NoeManeuver>(o.noe), o.noe.duration_s);
  // The inversion's model: the printed slips of (13)-(14), if any, on the aircraft's constants.
  scenario.design_slips = parse_slips(o.slips);
  return scenario;
}

// The second, independent method on Picard's grid: how far apart are they?
BoundedSolution collocation_check(const InternalDynamics& dynamics,
                                  const InversionOptions& inversion) {
  CollocationOptions collocation_options;
  collocation_options.step_s = inversion.step_s;
  collocation_options.truncation_tolerance = inversion.truncation_tolerance;
  return invert_collocation(dynamics, collocation_options);
}

void run_fig5(Fig5Options o) {
  ResultFolder folder(o.common.out, "fig5");  // before the work: a bad --out fails at once
  NoeParameters& noe = o.noe;
  noe.speed_before_mps = noe.speed_mps;
  const Scenario scenario = fig5_scenario(o);
  const ScaledModel model = design_model(scenario);
  const std::shared_ptr<const Command> command = scenario.command;
  const InternalDynamics dynamics(model, command, design_airspeed_mps(scenario));
  const BoundedSolution solution = invert_picard(dynamics, o.inversion);
  const double residual = inversion_residual(dynamics, solution);
  const BoundedSolution check = collocation_check(dynamics, o.inversion);
  const double method_difference = max_difference(check.theta, solution.theta);
  const double threshold = 1e-6;
  const Actuation actuation = actuation_outside(solution, noe.duration_s, threshold);
  const CsvTable table = theta_star_table(model, *command, solution, o.common.smoke ? 50 : 1);
  const PitchReferencePoint at_zero = BoundedPitchReference(solution).at(0.0);
  const std::vector<double>& t = solution.grid.t;
  json document;
  document["model"] = to_json(model);
  document["slips"] = to_json(model.slips);
  document["command"] = command->describe();
  document["inversion_options"] = {{"step_s", o.inversion.step_s},
                                   {"tolerance_rad", o.inversion.tolerance_rad},
                                   {"truncation_tolerance", o.inversion.truncation_tolerance}};
  document["theta_star_0_rad"] = at_zero.theta;
  document["theta_star_dot_0_radps"] = at_zero.theta_dot;
  document["trim_theta_rad"] = solution.trim_theta;
  document["iterations"] = solution.history.size();
  document["final_update"] = solution.history.back().update_rad;
  document["residual_41"] = residual;
  document["pre_actuation_s"] = actuation.pre_s;
  document["collocation_iterations"] = check.history.size();
  document["picard_minus_collocation_max_rad"] = method_difference;
  document["post_actuation_s"] = actuation.post_s;
  document["pre_actuation_threshold_rad"] = threshold;
  document["horizon_s"] = {t.front(), t.back()};
  document["grid_points"] = t.size();
  document["saddle_eigenvalues"] = {dynamics.stable_eigenvalue(), dynamics.unstable_eigenvalue()};
  add_solution_shape(document, solution);

  experiments::check_inversion_health(solution, residual);
  check_at_most(method_difference,
                kAgreementPerTolerance * o.inversion.tolerance_rad +
                    kAgreementPerExcursion * excursion_from_trim(solution),
                "max |theta_Picard - theta_collocation|", "rad",
                "10 x the Picard tolerance + 1e-3 of max |theta* - trim|");
  check_numbers_sane(document, "metrics.json");
  check_numbers_sane(table, "theta_star.csv");
  table.write(folder.file("theta_star.csv"));
  write_json(folder.file("metrics.json"), with_provenance(document));
  folder.commit();
  print_summary(document, noe, o.common.out);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fig 5: ideal driven dynamics of the NOE manoeuvre (stable inversion)", "fig5"};
  Fig5Options options;
  add_options(app, options);
  return ctol::experiments::run_experiment(argc, argv, app, [&] { run_fig5(options); });
}
