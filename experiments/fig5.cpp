// `make fig5`: the bounded solution theta*(t) of the internal dynamics (41)-(42) along the NOE
// command, by noncausal stable inversion (Picard, Devasia-Chen-Paden), with the pre- and
// post-actuation outside [0, 120] s.
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/collocation_inversion.hpp"
#include "ctol/results_io.hpp"
#include "ctol/stable_inversion.hpp"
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

}  // namespace

int main(int argc, char** argv) {
  using namespace ctol;
  CLI::App app{"Fig 5: ideal driven dynamics of the NOE manoeuvre (stable inversion)", "fig5"};
  experiments::CommonOptions options;
  experiments::add_common_options(app, options, "fig5");
  NoeParameters noe;
  experiments::add_noe_options(app, noe);
  experiments::add_number_option(app, "--speed", noe.speed_mps, "commanded speed, m/s", 10, 400);
  InversionOptions inversion;
  experiments::add_number_option(app, "--step", inversion.step_s, "grid step, s", 1e-4, 0.1);
  experiments::add_number_option(app, "--tolerance", inversion.tolerance_rad,
                                 "Picard stop on the update, rad", 1e-14, 1e-3);
  std::string slips = "none";
  experiments::add_slips_option(app, slips);
  return experiments::run_experiment(argc, argv, app, [&] {
    ResultFolder folder(options.out, "fig5");  // before the work: a bad --out fails at once
    // The inversion's model: the printed slips of (13)-(14), if any, on the aircraft's constants.
    ScaledModel model = scale(experiments::load_aircraft(options));
    model.slips = parse_slips(slips);
    noe.speed_before_mps = noe.speed_mps;
    const auto command = std::make_shared<const NoeManeuver>(noe);
    const InternalDynamics dynamics(model, command, noe.speed_mps);
    const BoundedSolution solution = invert_picard(dynamics, inversion);
    const double residual = inversion_residual(dynamics, solution);
    // The second, independent method on the same grid: how far apart are they?
    CollocationOptions collocation_options;
    collocation_options.step_s = inversion.step_s;
    collocation_options.truncation_tolerance = inversion.truncation_tolerance;
    const BoundedSolution check = invert_collocation(dynamics, collocation_options);
    double method_difference = 0.0;
    for (std::size_t i = 0; i < check.theta.size() && i < solution.theta.size(); ++i) {
      method_difference = std::max(method_difference, std::abs(check.theta[i] - solution.theta[i]));
    }

    // Pre-actuation: how long before t = 0 theta* leaves trim by more than 1 microradian.
    const double threshold = 1e-6;
    double pre_actuation = 0.0, post_actuation = 0.0;
    const std::vector<double>& t = solution.grid.t;
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (std::abs(solution.theta[i] - solution.trim_theta) > threshold) {
        if (t[i] < 0.0) pre_actuation = std::max(pre_actuation, -t[i]);
        if (t[i] > noe.duration_s) post_actuation = std::max(post_actuation, t[i] - noe.duration_s);
      }
    }
    CsvTable table({"t_s", "theta_star_rad", "theta_star_dot_radps", "theta_star_ddot_radps2",
                    "ux_star", "zc_m", "zc_ddot_mps2"});
    const std::size_t stride = options.smoke ? 50 : 1;
    for (std::size_t i = 0; i < t.size(); i += stride) {
      const CommandPoint c = command->at(t[i]);
      const Controls u =
          exact_tracking_controls(model, c, solution.theta[i], solution.theta_dot[i]);
      table.add_row({t[i], solution.theta[i], solution.theta_dot[i], solution.theta_ddot_right[i],
                     u.u_x, c.z, c.z_ddot});
    }
    const BoundedPitchReference reference(solution);
    const PitchReferencePoint at_zero = reference.at(0.0);
    nlohmann::json document;
    document["model"] = to_json(model);
    document["slips"] = to_json(model.slips);
    document["command"] = command->describe();
    document["inversion_options"] = {{"step_s", inversion.step_s},
                                     {"tolerance_rad", inversion.tolerance_rad},
                                     {"truncation_tolerance", inversion.truncation_tolerance}};
    document["theta_star_0_rad"] = at_zero.theta;
    document["theta_star_dot_0_radps"] = at_zero.theta_dot;
    document["trim_theta_rad"] = solution.trim_theta;
    document["iterations"] = solution.history.size();
    document["final_update"] = solution.history.back().update_rad;
    document["residual_41"] = residual;
    document["pre_actuation_s"] = pre_actuation;
    document["collocation_iterations"] = check.history.size();
    document["picard_minus_collocation_max_rad"] = method_difference;
    document["post_actuation_s"] = post_actuation;
    document["pre_actuation_threshold_rad"] = threshold;
    document["horizon_s"] = {t.front(), t.back()};
    document["grid_points"] = t.size();
    document["saddle_eigenvalues"] = {dynamics.stable_eigenvalue(), dynamics.unstable_eigenvalue()};
    document["history"] = nlohmann::json::array();
    for (const InversionIteration& it : solution.history)
      document["history"].push_back(to_json(it));
    double theta_min = solution.theta.front(), theta_max = theta_min;
    for (double value : solution.theta) {
      theta_min = std::min(theta_min, value);
      theta_max = std::max(theta_max, value);
    }
    document["theta_star_range_rad"] = {theta_min, theta_max};

    experiments::check_inversion_health(solution, residual);
    check_at_most(method_difference,
                  kAgreementPerTolerance * inversion.tolerance_rad +
                      kAgreementPerExcursion * excursion_from_trim(solution),
                  "max |theta_Picard - theta_collocation|", "rad",
                  "10 x the Picard tolerance + 1e-3 of max |theta* - trim|");
    check_numbers_sane(document, "metrics.json");
    check_numbers_sane(table, "theta_star.csv");
    table.write(folder.file("theta_star.csv"));
    write_json(folder.file("metrics.json"), document);
    folder.commit();
    fmt::print("fig5: stable inversion of the NOE command ({} m, {} s, {} m/s)\n", noe.height_m,
               noe.duration_s, noe.speed_mps);
    fmt::print("  {} Picard iterations, final update {:.3g} rad, residual of (41) {:.3g} rad/s^2\n",
               solution.history.size(), solution.history.back().update_rad, residual);
    fmt::print(
        "  Newton collocation: {} iterations, max |theta_Picard - theta_collocation| {:.2g} rad\n",
        check.history.size(), method_difference);
    fmt::print("  theta*(0) = {:.6f} rad (trim {:.6f}), theta*'(0) = {:.6f} rad/s\n", at_zero.theta,
               solution.trim_theta, at_zero.theta_dot);
    fmt::print("  pre-actuation {:.2f} s, post-actuation {:.2f} s (|theta* - trim| > 1e-6 rad)\n",
               pre_actuation, post_actuation);
    fmt::print("  wrote {}\n", options.out.string());
  });
}
