// `make gains`: the suite's LQR gains beside the printed ones, and the nominal pitch row
// (a42, a43, a44) that the printed gains imply (docs/reconstruction.md, Calibration targets).
#include <fmt/format.h>
#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "ctol/control/gain_fit.hpp"
#include "ctol/linalg/eigenvalues.hpp"
#include "ctol/results/provenance.hpp"
#include "ctol/results/results_io.hpp"
#include "experiment_common.hpp"

int main(int argc, char** argv) {
  using namespace ctol;
  CLI::App app{"Gains study: LQR on the suite's nominal system vs the printed gains", "gains"};
  experiments::CommonOptions options;
  experiments::add_common_options(app, options, "gains");
  double airspeed = 130.0;
  experiments::add_number_option(app, "--airspeed", airspeed, "nominal airspeed, m/s", 10, 400);
  return experiments::run_experiment(argc, argv, app, [&] {
    ResultFolder folder(options.out, "gains");  // before the work: a bad --out fails at once
    const ScaledModel model = scale(experiments::load_aircraft(options));
    const NominalSystem nominal = nominal_system(model, airspeed);
    const LqrDesign design = design_pitch_loop(nominal);
    const Eigen::Vector4d lqr = design.K.row(0).transpose();
    const Eigen::Vector4d printed = printed_k();
    // b4 = 1/eps with the paper's nominal eps; start from the suite's own pitch row.
    const double b4 = 1.0 / model.eps;
    const Eigen::Vector3d start(nominal.A(3, 1), nominal.A(3, 2), nominal.A(3, 3));
    const PitchRowFit fit = fit_pitch_row_to_gains(printed, b4, start);
    // Do the printed gains stabilise the suite's own nominal system?
    const Eigen::Matrix4d closed = nominal.A - nominal.B * printed.transpose();
    const Eigen::VectorXcd printed_poles = eigenvalues(closed).values;
    double printed_max_real = -1e300;
    for (Eigen::Index i = 0; i < printed_poles.size(); ++i) {
      printed_max_real = std::max(printed_max_real, printed_poles[i].real());
    }

    auto as_vector = [](const auto& v) {
      return std::vector<double>(v.data(), v.data() + v.size());
    };
    nlohmann::json document;
    document["model"] = to_json(model);
    document["nominal"] = to_json(nominal);
    document["airspeed_mps"] = airspeed;
    document["lqr_k"] = as_vector(lqr);
    document["printed_k"] = as_vector(printed);
    document["lqr_minus_printed"] = as_vector(Eigen::Vector4d(lqr - printed));
    document["care_relative_residual"] = design.care_relative_residual;
    document["suite_a42_a43_a44"] = {nominal.A(3, 1), nominal.A(3, 2), nominal.A(3, 3)};
    document["fitted_a42_a43_a44"] = as_vector(fit.a);
    document["fitted_b4"] = fit.b4;
    document["fitted_k"] = as_vector(fit.k);
    document["fit_max_gain_difference"] = fit.max_gain_difference;
    document["printed_k_on_suite_nominal_max_real_pole"] = printed_max_real;
    check_numbers_sane(document, "metrics.json");
    write_json(folder.file("metrics.json"), with_provenance(document));
    folder.commit();

    fmt::print("gains: LQR with Q = diag(0.5, 5, 1, 1), R = 0.1 at {} m/s\n", airspeed);
    fmt::print("  printed k      [{:9.4f}]\n", fmt::join(printed.data(), printed.data() + 4, ", "));
    fmt::print("  suite LQR k    [{:9.4f}]\n", fmt::join(lqr.data(), lqr.data() + 4, ", "));
    fmt::print("  suite pitch row (a42, a43, a44) = ({:.4f}, {:.4f}, {:.4f}), b4 {:.4f}\n",
               nominal.A(3, 1), nominal.A(3, 2), nominal.A(3, 3), nominal.B(3));
    fmt::print(
        "  row implied by the printed k    = ({:.4f}, {:.4f}, {:.4f}), b4 {:.4f}; "
        "max |k - printed| {:.2g}\n",
        fit.a[0], fit.a[1], fit.a[2], fit.b4, fit.max_gain_difference);
    fmt::print("  printed k on the suite's nominal system: max real part of poles {:.4f}\n",
               printed_max_real);
    fmt::print("  wrote {}\n", (options.out / "metrics.json").string());
  });
}
