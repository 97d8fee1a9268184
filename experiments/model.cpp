// `make model`: the scaled constants, level trims and the nominal system (24) of an aircraft.
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/model/calibration.hpp"
#include "ctol/model/normal_form.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "experiment_common.hpp"

int main(int argc, char** argv) {
  using namespace ctol;
  CLI::App app{"Scaled model constants, trim and the nominal nonminimum phase system (24)",
               "model"};
  experiments::CommonOptions options;
  experiments::add_common_options(app, options, "model");
  double airspeed = 130.0;
  experiments::add_number_option(app, "--airspeed", airspeed, "nominal airspeed, m/s", 10, 400);
  return experiments::run_experiment(argc, argv, app, [&] {
    ResultFolder folder(options.out, "model");  // before the work: a bad --out fails at once
    const AircraftData aircraft = experiments::load_aircraft(options);
    const ScaledModel model = scale(aircraft);
    const NominalSystem nominal = nominal_system(model, airspeed);
    const TrimPoint trim100 = trim_level_flight(model, 100.0);
    const TrimPoint trim130 = trim_level_flight(model, 130.0);
    const Eigen::Vector2d zero = zero_dynamics_eigenvalues(nominal);
    const double eq18 = zero_dynamics_coefficient_eq18(model, airspeed);

    nlohmann::json metrics;
    metrics["aircraft"] = to_json(aircraft);
    metrics["model"] = to_json(model);
    metrics["trim_theta_rad"] = {{"V100", trim100.theta}, {"V130", trim130.theta}};
    metrics["trim_thrust_ux"] = {{"V100", trim100.controls.u_x}, {"V130", trim130.controls.u_x}};
    metrics["nominal"] = to_json(nominal);
    metrics["nominal"]["airspeed_mps"] = airspeed;
    metrics["zero_dynamics_coefficient"] = {{"from_A", nominal.A(3, 2)}, {"eq18", eq18}};
    check_numbers_sane(metrics, "metrics.json");
    write_json(folder.file("metrics.json"), with_provenance(metrics));
    folder.commit();

    fmt::print("model: {}\n", aircraft.name);
    fmt::print("  a_l {:.6g}  a_d {:.6g}  c {:.6g}  b {:.6g}\n", model.a_l, model.a_d, model.c,
               model.b);
    fmt::print("  K1 {:.6g}  K2/m {:.6g}  K3 {:.6g}  eps {:.6g}  g {}\n", model.K1, model.K2_over_m,
               model.K3, model.eps, model.g);
    fmt::print("  level trim theta: {:.6f} rad at 100 m/s, {:.6f} rad at 130 m/s\n", trim100.theta,
               trim130.theta);
    fmt::print("  nominal at {} m/s: a42 {:.5g}  a43 {:.5g}  a44 {:.5g}  b4 {:.5g}\n", airspeed,
               nominal.A(3, 1), nominal.A(3, 2), nominal.A(3, 3), nominal.B(3));
    fmt::print(
        "  zero dynamics: eigenvalues {:.5g}, {:.5g} 1/s; coefficient {:.5g} (A), {:.5g} "
        "(eq 18 closed form)\n",
        zero[0], zero[1], nominal.A(3, 2), eq18);
    fmt::print("  wrote {}\n", (options.out / "metrics.json").string());
  });
}
