// "iterative_learning": iterative learning control of the scenario's manoeuvre on top of the
// paper's feedback (iterative_learning.hpp, docs/iterative-learning.md).
#include "ctol/controllers/iterative_learning.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/model/normal_form.hpp"

namespace ctol {
namespace {

constexpr std::size_t kMaxTrials = 100;

}  // namespace

LearningTrial learning_trial(std::size_t index, const TrialFlight& flight,
                             const LearningTrackingController& controller) {
  LearningTrial t;
  t.trial = index;
  double sum = 0.0;
  const std::size_t n = std::min(flight.error_x_m.size(), flight.error_z_m.size());
  for (std::size_t k = 0; k < n; ++k) {
    const double ex = flight.error_x_m[k], ez = flight.error_z_m[k];
    const double total = std::sqrt(ex * ex + ez * ez);
    t.max_total_error_m = std::max(t.max_total_error_m, total);
    t.max_abs_ex_m = std::max(t.max_abs_ex_m, std::abs(ex));
    t.max_abs_ez_m = std::max(t.max_abs_ez_m, std::abs(ez));
    sum += total * total;
  }
  t.rms_total_error_m = n > 0 ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  if (controller.correction_x()) t.max_abs_correction_x_g = controller.correction_x()->max_abs();
  if (controller.correction_z()) t.max_abs_correction_z_g = controller.correction_z()->max_abs();
  t.failure = flight.failure;
  t.failed_at_s = flight.failed_at_s;
  t.within_limits = flight.within_limits;
  return t;
}

namespace {

nlohmann::json to_json(const LearningSettings& s) {
  return {{"trials", s.trials},
          {"start", to_string(s.start)},
          {"q_cutoff_hz", s.q_cutoff_hz},
          {"input_weight", s.input_weight},
          {"input_norm_weight", s.input_norm_weight},
          {"x_error_weight", s.x_error_weight},
          {"z_error_weight", s.z_error_weight},
          {"update",
           "norm-optimal with an input penalty on the design model's linearisation (x "
           "loop (25), (24) closed by (26)), Q zero-phase Butterworth (2nd order, "
           "forward and backward)"}};
}

// The grid of the trials: the first trial's. Every trial flies the same scenario, so the same
// grid; one that does not is a bug of the runner, refused.
struct Grid {
  double start_s = 0.0;
  double step_s = 0.0;
  std::size_t steps = 0;  // samples - 1
};

Grid grid_of(const TrialFlight& flight) {
  if (!(flight.output_step_s > 0.0)) {
    throw DesignError("iterative_learning: the trial's output step is not positive");
  }
  const double span = flight.end_s - flight.start_s;
  // Rounded to the nearest whole step, as the simulation's output grid is (simulation.hpp).
  const auto steps = static_cast<std::size_t>(std::llround(span / flight.output_step_s));
  if (steps < 1) throw DesignError("iterative_learning: a trial of less than one output step");
  return {flight.start_s, flight.output_step_s, steps};
}

std::shared_ptr<const SampledSignal> signal_of(const Grid& grid, std::vector<double> values) {
  return std::make_shared<const SampledSignal>(grid.start_s, grid.step_s, std::move(values));
}

std::unique_ptr<LearningTrackingController> with_corrections(
    const LearningTrackingController& base, std::shared_ptr<const SampledSignal> x,
    std::shared_ptr<const SampledSignal> z, std::shared_ptr<const nlohmann::json> learning) {
  return std::make_unique<LearningTrackingController>(base.base(), std::move(x), std::move(z),
                                                      base.name(), std::move(learning));
}

ParameterList learning_parameters() {
  const LearningSettings d;
  ParameterList list = feedback_gain_parameters(d.gains);
  list.push_back({.name = "trials",
                  .default_value = static_cast<double>(d.trials),
                  .description = "N, a whole number: trials 0..N-1 are flown in the design, the "
                                 "run is trial N (0: the paper's controller, nothing learned)",
                  .minimum = 0.0,
                  .maximum = static_cast<double>(kMaxTrials)});
  list.push_back({.name = "start",
                  .type = ParameterType::text,
                  .default_value = std::string(to_string(d.start)),
                  .description = "trial 0's pitch reference: stable_inversion (the paper's theta*; "
                                 "ILC learns what the model cannot see) or trim (no model-based "
                                 "feedforward; ILC learns all of it)",
                  .choices = {"stable_inversion", "trim"}});
  list.push_back({.name = "q_cutoff_hz",
                  .default_value = d.q_cutoff_hz,
                  .description = "cutoff of the zero-phase Butterworth Q filter, Hz (below the "
                                 "Nyquist frequency of the scenario's output step)",
                  .minimum = 0.0,
                  .maximum = 1e3,
                  .minimum_excluded = true});
  list.push_back({.name = "input_weight",
                  .default_value = d.input_weight,
                  .description = "norm-optimal weight r of a correction's change against the "
                                 "error, per sample, scaled units (s^4/g^2): smaller learns faster "
                                 "and trusts the model more",
                  .minimum = 0.0,
                  .maximum = 1e6,
                  .minimum_excluded = true});
  list.push_back({.name = "input_norm_weight",
                  .default_value = d.input_norm_weight,
                  .description = "weight s of the correction itself, per sample, scaled units "
                                 "(s^4/g^2): keeps the corrections bounded where the model barely "
                                 "acts (0: none, the plain norm-optimal update)",
                  .minimum = 0.0,
                  .maximum = 1e6});
  list.push_back({.name = "x_error_weight",
                  .default_value = d.x_error_weight,
                  .description = "norm-optimal weight of e_x per sample (0: the x loop learns "
                                 "nothing)",
                  .minimum = 0.0,
                  .maximum = 1e6});
  list.push_back({.name = "z_error_weight",
                  .default_value = d.z_error_weight,
                  .description = "norm-optimal weight of e_z per sample (0: the z loop learns "
                                 "nothing)",
                  .minimum = 0.0,
                  .maximum = 1e6});
  return list;
}

std::unique_ptr<Controller> make_iterative_learning(const DesignContext& c,
                                                    const nlohmann::json& p) {
  return std::move(learn_feedforward(c, learning_settings_from(p)).controller);
}

}  // namespace

const char* to_string(LearningStart start) {
  return start == LearningStart::trim ? "trim" : "stable_inversion";
}

LearningSettings learning_settings_from(const nlohmann::json& p) {
  LearningSettings s;
  s.gains = feedback_gains_from(p);
  const double trials = p["trials"].get<double>();
  if (trials != std::floor(trials)) {
    throw ParameterError("parameters.trials", fmt::format("{} is not a whole number", trials));
  }
  s.trials = static_cast<std::size_t>(trials);
  s.start = p["start"].get<std::string>() == "trim" ? LearningStart::trim
                                                    : LearningStart::stable_inversion;
  s.q_cutoff_hz = p["q_cutoff_hz"].get<double>();
  s.input_weight = p["input_weight"].get<double>();
  s.input_norm_weight = p["input_norm_weight"].get<double>();
  s.x_error_weight = p["x_error_weight"].get<double>();
  s.z_error_weight = p["z_error_weight"].get<double>();
  return s;
}

nlohmann::json to_json(const LearningTrial& t) {
  nlohmann::json j = {{"trial", t.trial},
                      {"max_total_error_m", t.max_total_error_m},
                      {"rms_total_error_m", t.rms_total_error_m},
                      {"max_abs_ex_m", t.max_abs_ex_m},
                      {"max_abs_ez_m", t.max_abs_ez_m},
                      {"max_abs_correction_x_g", t.max_abs_correction_x_g},
                      {"max_abs_correction_z_g", t.max_abs_correction_z_g},
                      {"within_limits", nullptr},
                      {"failure", nullptr},
                      {"failed_at_s", nullptr}};
  if (t.within_limits) j["within_limits"] = *t.within_limits;
  if (t.failure) {
    j["failure"] = *t.failure;
    j["failed_at_s"] = t.failed_at_s;
  }
  return j;
}

std::unique_ptr<LearningTrackingController> unlearned_controller(const DesignContext& c,
                                                                 const LearningSettings& s) {
  std::shared_ptr<const PitchReference> reference;
  if (s.start == LearningStart::trim) {
    reference = trim_pitch_reference(c);
  } else {
    reference = feedforward_of(c);
  }
  return std::make_unique<LearningTrackingController>(
      TrackingController(c.design_model, c.command, s.gains, reference, "iterative_learning"),
      nullptr, nullptr, "iterative_learning");
}

namespace {

using Signal = std::shared_ptr<const SampledSignal>;

// The update between two trials on the grid of the first: u_{j+1} = Q (u_j + du_j).
class TrialUpdate {
 public:
  TrialUpdate(const DesignContext& c, const LearningSettings& s, const TrialFlight& first)
      : s_(s), g_(c.design_model.g), grid_(checked_grid(s, first)), update_(make_update(c, s)) {}

  // The corrections of the next trial, from `flight` (trial `j`), flown with `x` and `z`.
  std::pair<Signal, Signal> next(std::size_t j, const TrialFlight& flight, const Signal& x,
                                 const Signal& z) const {
    const Eigen::MatrixXd du = update_(errors_of(j, flight), inputs_of(x, z));
    std::vector<Signal> next(2);
    for (Eigen::Index channel = 0; channel < 2; ++channel) {
      const Signal& now = channel == 0 ? x : z;
      std::vector<double> values(grid_.steps);
      for (std::size_t k = 0; k < grid_.steps; ++k) {
        values[k] = (now ? now->values()[k] : 0.0) + du(channel, static_cast<Eigen::Index>(k));
      }
      next[static_cast<std::size_t>(channel)] =
          signal_of(grid_, zero_phase_lowpass(values, s_.q_cutoff_hz, grid_.step_s));
    }
    return {next[0], next[1]};
  }

 private:
  static Grid checked_grid(const LearningSettings& s, const TrialFlight& first) {
    const Grid grid = grid_of(first);
    if (!(s.q_cutoff_hz < 0.5 / grid.step_s)) {
      throw ParameterError("parameters.q_cutoff_hz",
                           fmt::format("{} Hz is not below the Nyquist frequency {} Hz of the "
                                       "scenario's output step {} s",
                                       s.q_cutoff_hz, 0.5 / grid.step_s, grid.step_s));
    }
    return grid;
  }

  NormOptimalUpdate make_update(const DesignContext& c, const LearningSettings& s) const {
    const Eigen::Matrix2d W = Eigen::Vector2d(s.x_error_weight, s.z_error_weight).asDiagonal();
    return {tracking_learning_model(nominal_system(c.design_model, c.airspeed_mps), s.gains,
                                    grid_.step_s),
            grid_.steps, W, s.input_weight * Eigen::Matrix2d::Identity(),
            s.input_norm_weight * Eigen::Matrix2d::Identity()};
  }

  // The errors (e_x, e_z)/g of a trial, 2 x (steps + 1).
  Eigen::MatrixXd errors_of(std::size_t j, const TrialFlight& flight) const {
    const std::size_t samples = grid_.steps + 1;
    if (flight.error_x_m.size() != samples || flight.error_z_m.size() != samples) {
      throw DesignError(
          fmt::format("iterative_learning: trial {} has {} samples where the first had {}", j,
                      flight.error_x_m.size(), samples));
    }
    Eigen::MatrixXd error(2, static_cast<Eigen::Index>(samples));
    for (std::size_t k = 0; k < samples; ++k) {
      error(0, static_cast<Eigen::Index>(k)) = flight.error_x_m[k] / g_;
      error(1, static_cast<Eigen::Index>(k)) = flight.error_z_m[k] / g_;
    }
    return error;
  }

  // The corrections a trial flew, 2 x steps (zero where there are none).
  Eigen::MatrixXd inputs_of(const Signal& x, const Signal& z) const {
    Eigen::MatrixXd input = Eigen::MatrixXd::Zero(2, static_cast<Eigen::Index>(grid_.steps));
    for (std::size_t k = 0; k < grid_.steps; ++k) {
      if (x) input(0, static_cast<Eigen::Index>(k)) = x->values()[k];
      if (z) input(1, static_cast<Eigen::Index>(k)) = z->values()[k];
    }
    return input;
  }

  const LearningSettings& s_;
  double g_;
  Grid grid_;
  NormOptimalUpdate update_;
};

// What the controller's parameters() say of its learning.
nlohmann::json learning_record(const LearningSettings& s, const LearningOutcome& outcome) {
  nlohmann::json learning = to_json(s);
  learning["trials_flown"] = nlohmann::json::array();
  for (const LearningTrial& t : outcome.trials) learning["trials_flown"].push_back(to_json(t));
  learning["run_is_trial"] = outcome.next_trial;
  learning["stopped"] = outcome.stopped ? nlohmann::json(*outcome.stopped) : nlohmann::json();
  return learning;
}

}  // namespace

LearningOutcome learn_feedforward(const DesignContext& c, const LearningSettings& s) {
  if (!c.fly_trial) {
    throw DesignError(
        "iterative_learning: the design context has no plant to fly its trials on (a context made "
        "in code; design_context(scenario) gives one)");
  }
  if (s.trials > kMaxTrials) {
    throw InputError(fmt::format("iterative_learning: at most {} trials", kMaxTrials));
  }
  LearningOutcome outcome;
  std::unique_ptr<LearningTrackingController> controller = unlearned_controller(c, s);
  // The corrections flown by the last trial that reached the end (none before the first).
  Signal kept_x, kept_z;
  std::optional<TrialUpdate> update;
  for (std::size_t j = 0; j < s.trials; ++j) {
    const TrialFlight flight = c.fly_trial(*controller);
    outcome.trials.push_back(learning_trial(j, flight, *controller));
    if (flight.failure) {
      outcome.stopped =
          fmt::format("trial {} stopped at {:.2f} s: {}", j, flight.failed_at_s, *flight.failure);
      break;
    }
    kept_x = controller->correction_x();
    kept_z = controller->correction_z();
    if (!update) update.emplace(c, s, flight);
    const auto [x, z] = update->next(j, flight, kept_x, kept_z);
    controller = with_corrections(*controller, x, z, nullptr);
  }
  // Stopped at trial j: the controller flies again the corrections of trial j - 1 (or none).
  outcome.next_trial = !outcome.stopped             ? outcome.trials.size()
                       : outcome.trials.size() >= 2 ? outcome.trials.size() - 2
                                                    : 0;
  const auto learning = std::make_shared<const nlohmann::json>(learning_record(s, outcome));
  // A stop keeps the corrections of the last trial that reached the end.
  outcome.controller = outcome.stopped ? with_corrections(*controller, kept_x, kept_z, learning)
                                       : with_corrections(*controller, controller->correction_x(),
                                                          controller->correction_z(), learning);
  return outcome;
}

CTOL_REGISTER(ControllerRegistry,
              {.name = "iterative_learning",
               .summary = "iterative learning control: the paper's controller flown in trials "
                          "on the scenario's plant, its feedforward corrected between trials "
                          "(norm-optimal update, zero-phase Q filter); the run is the last trial",
               .parameters = learning_parameters(),
               .make = make_iterative_learning,
               .rank = 50});

}  // namespace ctol
