// `make bench-peer`, first step: what the SciPy peer (bench/peer/peer.py) needs to do the same work
// as the suite, and the suite's own numbers it must reproduce. Writes <out>/peer_inputs.json and
// <out>/peer_reference_feedback_only.csv (the total error of the rtol 1e-13 reference run).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "closed_loop_cases.hpp"
#include "ctol/model/normal_form.hpp"

namespace {

using namespace ctol;

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json state_json(const State& s) {
  return std::vector<double>(s.data(), s.data() + 6);
}

// The benchmark's transform call (bench_ctol.cpp, BM_ControlTransform).
nlohmann::json transform_case(const ScaledModel& model) {
  State s;
  s << 120.0, 130.0 / 9.80665, 4.0, 0.45, 0.06, 0.01;
  const Demand d{0.01, 0.03};
  const Controls u = transform_controls(model, s, d);
  return {{"state", state_json(s)}, {"demand", {d.v_x, d.v_z}}, {"controls", {u.u_x, u.u_m}}};
}

nlohmann::json care_case(const ScaledModel& model) {
  const NominalSystem nominal = nominal_system(model, 130.0);
  const LqrWeights weights;
  const LqrDesign design = design_pitch_loop(nominal, weights);
  return {{"A", matrix_json(nominal.A)},
          {"B", matrix_json(nominal.B)},
          {"Q", matrix_json(weights.Q)},
          {"R", weights.R},
          {"K", matrix_json(design.K)}};
}

nlohmann::json feedback_only_case(const ScaledModel& model, const std::filesystem::path& out) {
  const bench::ClosedLoopRun run(bench::ClosedLoopCase::feedback_only);
  OdeOptions reference_options;
  reference_options.relative_tolerance = 1e-13;
  const SimulationResult reference = run.run(reference_options);
  const std::vector<double> reference_error = bench::total_error(reference);
  std::ofstream csv(out / "peer_reference_feedback_only.csv");
  csv << "t_s,total_error_m\n";
  csv.precision(17);
  for (std::size_t i = 0; i < reference.samples.size(); ++i)
    csv << reference.samples[i].t << ',' << reference_error[i] << '\n';
  const SimulationResult figures = run.run(OdeOptions{});  // the figures' setting
  const FeedbackGains gains = printed_gains_feedback_only();
  return {
      {"speed_mps", 130.0},
      {"speed_before_mps", 100.0},
      {"height_m", 250.0},
      {"duration_s", 120.0},
      {"output_step_s", 0.01},
      {"gains", to_json(gains)},
      {"theta_reference", trim_level_flight(model, 130.0).theta},
      {"initial_state", state_json(trim_level_flight(model, 100.0).state)},
      {"max_total_error_m", tracking_metrics(figures).max_total_error_m},
      {"default_deviation_m", bench::max_deviation(bench::total_error(figures), reference_error)},
      {"reference_max_total_error_m", tracking_metrics(reference).max_total_error_m}};
}

nlohmann::json inversion_case(const ScaledModel& model) {
  const auto command = std::make_shared<const NoeManeuver>();
  const InternalDynamics dynamics(model, command, 130.0);
  const InversionOptions options;
  const BoundedSolution solution = invert_picard(dynamics, options);
  const BoundedPitchReference reference(solution);
  return {{"speed_mps", 130.0},
          {"height_m", 250.0},
          {"duration_s", 120.0},
          {"trim_theta", dynamics.trim_theta()},
          {"a43", dynamics.a43()},
          {"a44", dynamics.a44()},
          {"step_s", options.step_s},
          {"tolerance_rad", options.tolerance_rad},
          {"truncation_tolerance", options.truncation_tolerance},
          {"stencil_points", options.stencil_points},
          {"grid_points", solution.grid.t.size()},
          {"grid_start_s", solution.grid.t.front()},
          {"grid_end_s", solution.grid.t.back()},
          {"iterations", solution.history.size()},
          {"theta_star_0", reference.at(0.0).theta},
          {"theta_dot_star_0", reference.at(0.0).theta_dot}};
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::filesystem::path out = argc > 1 ? argv[1] : "build/results/peer";
    std::filesystem::create_directories(out);
    const ScaledModel& model = bench::dc8_model();
    nlohmann::json document;
    document["model"] = to_json(model);
    document["transform"] = transform_case(model);
    document["care"] = care_case(model);
    document["feedback_only"] = feedback_only_case(model, out);
    document["inversion"] = inversion_case(model);
    std::ofstream(out / "peer_inputs.json") << document.dump(2) << "\n";
    std::printf("peer_values: wrote %s\n", (out / "peer_inputs.json").c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peer_values: %s\n", e.what());
    return 1;
  }
}
