// `make bench` (with bench/work_precision.gp): the work-precision data of the two 120 s closed
// loops. For each integrator configuration and rtol from 1e-4 to 1e-12 (half decades): CPU time
// (median of interleaved repetitions in this one process) against the accuracy, the largest
// deviation of the total-error trajectory from a reference run (CVODE Adams, rtol 1e-13).
// Writes <out>/work_precision.csv and <out>/work_precision.json (per case: the default's
// deviation and, per configuration, the cheapest rtol that is at least as accurate).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "closed_loop_cases.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/results/provenance.hpp"

namespace {

using namespace ctol;
using namespace ctol::bench;

std::vector<OdeOptions> configurations() {
  std::vector<OdeOptions> list;
  auto add = [&](OdeMethod method, auto change) {
    OdeOptions o;
    o.method = method;
    change(o);
    list.push_back(o);
  };
  add(OdeMethod::adams, [](OdeOptions&) {});  // the default (rtol 1e-10 in the figures)
  add(OdeMethod::adams, [](OdeOptions& o) {
    o.max_order = 6;
    o.linear_solver_setup_frequency = 50;
  });
  add(OdeMethod::bdf, [](OdeOptions&) {});
  add(OdeMethod::arkode_erk, [](OdeOptions& o) { o.erk_table = ErkTable::dormand_prince_7_4_5; });
  add(OdeMethod::arkode_erk, [](OdeOptions& o) { o.erk_table = ErkTable::fehlberg_13_7_8; });
  add(OdeMethod::dop853, [](OdeOptions&) {});
  add(OdeMethod::verner7, [](OdeOptions&) {});
  add(OdeMethod::verner7, [](OdeOptions& o) { o.interpolant = OdeInterpolant::hermite; });
  add(OdeMethod::verner7, [](OdeOptions& o) { o.interpolant = OdeInterpolant::free; });
  return list;
}

struct Point {
  std::string config;
  double rtol = 0.0;
  std::vector<double> cpu_s;
  double deviation_m = NAN;
  double max_total_error_m = NAN;
  long steps = 0, rhs_evaluations = 0;
  std::string error;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}

std::vector<Point> measure(const ClosedLoopRun& run, const std::vector<double>& reference,
                           int repetitions) {
  std::vector<Point> points;
  std::vector<OdeOptions> settings;
  for (const OdeOptions& base : configurations()) {
    for (int k = 0; k <= 16; ++k) {
      OdeOptions o = base;
      o.relative_tolerance = std::pow(10.0, -4.0 - 0.5 * k);
      settings.push_back(o);
      Point p;
      p.config = describe(o);
      p.rtol = o.relative_tolerance;
      points.push_back(p);
    }
  }
  // Repetitions outermost: every setting sees the same mix of machine load.
  for (int r = 0; r < repetitions; ++r) {
    for (std::size_t i = 0; i < settings.size(); ++i) {
      Point& p = points[i];
      if (!p.error.empty()) continue;
      try {
        const double start = process_cpu_seconds();
        const SimulationResult result = run.run(settings[i]);
        p.cpu_s.push_back(process_cpu_seconds() - start);
        if (r == 0) {
          p.deviation_m = max_deviation(total_error(result), reference);
          p.max_total_error_m = tracking_metrics(result).max_total_error_m;
          p.steps = result.statistics.steps;
          p.rhs_evaluations = result.statistics.rhs_evaluations;
        }
      } catch (const Error& e) {
        p.error = e.what();
      }
    }
  }
  return points;
}

// The cheapest point of each configuration at least as accurate as `target`.
nlohmann::json equal_accuracy(const std::vector<Point>& points, double target) {
  nlohmann::json best = nlohmann::json::object();
  for (const Point& p : points) {
    if (!p.error.empty() || !(p.deviation_m <= target)) continue;
    const double ms = 1e3 * median(p.cpu_s);
    if (!best.contains(p.config) || ms < best[p.config]["cpu_ms"].get<double>()) {
      best[p.config] = {{"rtol", p.rtol},
                        {"cpu_ms", ms},
                        {"deviation_m", p.deviation_m},
                        {"rhs_evaluations", p.rhs_evaluations},
                        {"steps", p.steps}};
    }
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::filesystem::path out = argc > 1 ? argv[1] : "build/results";
    const int repetitions = argc > 2 ? std::stoi(argv[2]) : 5;
    std::filesystem::create_directories(out);
    std::ofstream csv(out / "work_precision.csv.tmp");
    const double load_start = load_average();
    csv << "# load average (1 min) at start: " << load_start << "\n";
    csv << "case,config,rtol,cpu_ms,deviation_m,max_total_error_m,steps,rhs_evaluations,"
           "is_default\n";
    nlohmann::json summary;
    for (const ClosedLoopCase which :
         {ClosedLoopCase::feedback_only, ClosedLoopCase::feedforward}) {
      const ClosedLoopRun run(which);
      OdeOptions reference_options;
      reference_options.relative_tolerance = 1e-13;
      const std::vector<double> reference = total_error(run.run(reference_options));
      const std::vector<Point> points = measure(run, reference, repetitions);
      double default_deviation = NAN;
      for (const Point& p : points) {
        const bool is_default = p.config == "cvode-adams" && std::abs(p.rtol / 1e-10 - 1) < 1e-9;
        if (is_default) default_deviation = p.deviation_m;
        if (!p.error.empty()) {
          std::fprintf(stderr, "work_precision: %s %s rtol %g failed: %s\n",
                       to_string(which).c_str(), p.config.c_str(), p.rtol, p.error.c_str());
          continue;
        }
        char line[512];
        std::snprintf(line, sizeof line, "%s,%s,%.3g,%.6g,%.6g,%.12g,%ld,%ld,%d\n",
                      to_string(which).c_str(), p.config.c_str(), p.rtol, 1e3 * median(p.cpu_s),
                      p.deviation_m, p.max_total_error_m, p.steps, p.rhs_evaluations, is_default);
        csv << line;
      }
      summary[to_string(which)] = {
          {"default", {{"config", "cvode-adams"}, {"rtol", 1e-10}}},
          {"default_deviation_m", default_deviation},
          {"cheapest_at_default_accuracy", equal_accuracy(points, default_deviation)}};
    }
    summary["repetitions"] = repetitions;
    summary["load_average_start"] = load_start;
    summary["load_average_end"] = load_average();
    csv.close();
    std::filesystem::rename(out / "work_precision.csv.tmp", out / "work_precision.csv");
    std::ofstream(out / "work_precision.json") << ctol::with_provenance(summary).dump(2) << "\n";
    std::printf("work_precision: wrote %s (load %.2f -> %.2f)\n",
                (out / "work_precision.csv").c_str(), load_start, load_average());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "work_precision: %s\n", e.what());
    return 1;
  }
}
