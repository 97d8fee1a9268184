#include "closed_loop_cases.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "ctol/scenario/design_context.hpp"
#include "ctol/scenario/flight.hpp"
#include "ctol/scenario/run.hpp"
#include "ctol/scenario/scenario.hpp"

namespace ctol::bench {

const ScaledModel& dc8_model() {
  static const ScaledModel m = scale(dc8_default());
  return m;
}

std::string to_string(ClosedLoopCase c) {
  return c == ClosedLoopCase::feedback_only ? "feedback_only" : "feedforward";
}

struct ClosedLoopRun::Parts {
  Plant plant;
  std::unique_ptr<Controller> controller;
  State start;
};

namespace {

// The figure's own scenario file, its controller designed as every run is designed: in the
// scenario's context (the printed gains, theta* the level trim or the stable inversion).
std::unique_ptr<ClosedLoopRun::Parts> figure_run(ClosedLoopCase which) {
  const bool feedback_only = which == ClosedLoopCase::feedback_only;
  const Scenario scenario =
      read_scenario_file(std::filesystem::path(CTOL_SOURCE_DIR) /
                         (feedback_only ? "scenarios/fig2.json" : "scenarios/fig6.json"));
  const RunController controller =
      registered_controller(feedback_only ? "feedback_only" : "feedforward_feedback");
  return std::make_unique<ClosedLoopRun::Parts>(ClosedLoopRun::Parts{
      flown_plant(scenario), controller.make(design_context(scenario)), initial_state(scenario)});
}

}  // namespace

ClosedLoopRun::ClosedLoopRun(ClosedLoopCase which) : parts_(figure_run(which)) {}

ClosedLoopRun::~ClosedLoopRun() = default;

SimulationResult ClosedLoopRun::run(const OdeOptions& ode, double duration_s, double output_step_s,
                                    SampleRecord record) const {
  SimulationOptions options;
  options.record = record;
  options.duration_s = duration_s;
  options.output_step_s = output_step_s;
  options.ode = ode;
  return simulate_closed_loop(parts_->plant, *parts_->controller, parts_->start, options);
}

std::vector<NoeBatchCase> noe_batch(std::size_t count) {
  std::vector<NoeBatchCase> batch;
  batch.reserve(count);
  constexpr std::size_t kHeights = 7, kDurations = 5;  // coprime: every pair within 35 cases
  for (std::size_t i = 0; i < count; ++i) {
    batch.push_back({.height_m = 100.0 + 50.0 * static_cast<double>(i % kHeights),
                     .duration_s = 60.0 + 22.5 * static_cast<double>(i % kDurations)});
  }
  return batch;
}

std::size_t fly_noe_batch(const std::vector<NoeBatchCase>& batch, unsigned threads) {
  const RunController controller = registered_controller("feedforward_feedback");
  std::atomic<std::size_t> next{0}, passed{0};
  const auto work = [&] {
    for (std::size_t i = next++; i < batch.size(); i = next++) {
      const auto command =
          std::make_shared<const NoeManeuver>(NoeParameters{.speed_mps = 130.0,
                                                            .height_m = batch[i].height_m,
                                                            .duration_s = batch[i].duration_s,
                                                            .speed_before_mps = 130.0});
      const Scenario scenario =
          scenario_in_code("noe", dc8_default(), "dc8", command, batch[i].duration_s);
      if (fly(make_run(scenario, controller)).evaluation.verdict == Verdict::pass) ++passed;
    }
  };
  std::vector<std::thread> workers;
  for (unsigned t = 1; t < threads; ++t) workers.emplace_back(work);
  work();
  for (std::thread& w : workers) w.join();
  return passed;
}

std::vector<double> total_error(const SimulationResult& r) {
  std::vector<double> e;
  e.reserve(r.samples.size());
  for (const TrajectorySample& s : r.samples) {
    e.push_back(total_error_m(s, r.g));
  }
  return e;
}

double max_deviation(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("max_deviation: grids differ");
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) worst = std::max(worst, std::abs(a[i] - b[i]));
  return worst;
}

double process_cpu_seconds() {
  timespec now{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

double load_average() {
  std::ifstream in("/proc/loadavg");
  double load = -1.0;
  in >> load;
  return in ? load : -1.0;
}

}  // namespace ctol::bench
