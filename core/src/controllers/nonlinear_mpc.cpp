// "nonlinear_mpc": nonlinear model predictive control on the design model (docs/mpc.md). At
// every sample t_k = k Ts it solves the multiple-shooting program of mpc_transcription.hpp over
// [t_k, t_k + Tp] with Ipopt (exact Hessian, warm-started from the shifted previous solution) and
// holds the first controls until the next sample. A solve that fails or reaches its iteration
// cap falls back to the shifted previous plan. Built only when Ipopt is found.
#include <algorithm>
#include <cmath>
#include <memory>
#include <mutex>
#include <vector>

#include <fmt/format.h>
#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <nlohmann/json.hpp>

#include "ctol/controllers/controller_registry.hpp"
#include "ctol/controllers/mpc_transcription.hpp"
#include "ctol/foundation/cpu_time.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/foundation/parameters.hpp"
#include "ctol/model/trim.hpp"
#include "ctol/reference/manoeuvre_limits.hpp"

namespace ctol {
namespace {

std::mutex& solver_mutex() {
  static std::mutex mutex;
  return mutex;
}

bool all_finite(const double* values, int count) {
  return std::all_of(values, values + count, [](double v) { return std::isfinite(v); });
}

// A point of the program with its multipliers, as Ipopt left it.
struct Iterate {
  std::vector<double> x, z_lower, z_upper, lambda;
};

// The transcription as Ipopt's TNLP: `start` is the initial point (with multipliers when
// `warm`), `result` receives the solution.
class MpcProgram final : public Ipopt::TNLP {
 public:
  MpcProgram(const MpcTranscription& t, const Iterate& start, bool warm, Iterate& result)
      : t_(t), start_(start), warm_(warm), result_(result) {}

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jacobian,
                    Ipopt::Index& nnz_hessian, IndexStyleEnum& style) override {
    n = t_.variables();
    m = t_.constraints();
    nnz_jacobian = static_cast<Ipopt::Index>(t_.jacobian_pattern().size());
    nnz_hessian = static_cast<Ipopt::Index>(t_.hessian_pattern().size());
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, double* x_l, double* x_u, Ipopt::Index m, double* g_l,
                       double* g_u) override {
    t_.bounds({x_l, static_cast<std::size_t>(n)}, {x_u, static_cast<std::size_t>(n)},
              {g_l, static_cast<std::size_t>(m)}, {g_u, static_cast<std::size_t>(m)});
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool init_x, double* x, bool init_z, double* z_l,
                          double* z_u, Ipopt::Index m, bool init_lambda, double* lambda) override {
    if (init_x) std::copy_n(start_.x.begin(), n, x);
    if (init_z) {
      if (!warm_) return false;
      std::copy_n(start_.z_lower.begin(), n, z_l);
      std::copy_n(start_.z_upper.begin(), n, z_u);
    }
    if (init_lambda) {
      if (!warm_) return false;
      std::copy_n(start_.lambda.begin(), m, lambda);
    }
    return true;
  }
  bool eval_f(Ipopt::Index n, const double* x, bool, double& f) override {
    f = t_.cost({x, static_cast<std::size_t>(n)});
    return std::isfinite(f);
  }
  bool eval_grad_f(Ipopt::Index n, const double* x, bool, double* grad) override {
    t_.cost_gradient({x, static_cast<std::size_t>(n)}, {grad, static_cast<std::size_t>(n)});
    return all_finite(grad, n);
  }
  bool eval_g(Ipopt::Index n, const double* x, bool, Ipopt::Index m, double* g) override {
    t_.constraint_values({x, static_cast<std::size_t>(n)}, {g, static_cast<std::size_t>(m)});
    return all_finite(g, m);
  }
  bool eval_jac_g(Ipopt::Index n, const double* x, bool, Ipopt::Index, Ipopt::Index nnz,
                  Ipopt::Index* rows, Ipopt::Index* columns, double* values) override {
    if (values == nullptr) return pattern(t_.jacobian_pattern(), rows, columns);
    t_.jacobian({x, static_cast<std::size_t>(n)}, {values, static_cast<std::size_t>(nnz)});
    return all_finite(values, nnz);
  }
  bool eval_h(Ipopt::Index n, const double* x, bool, double cost_factor, Ipopt::Index m,
              const double* lambda, bool, Ipopt::Index nnz, Ipopt::Index* rows,
              Ipopt::Index* columns, double* values) override {
    if (values == nullptr) return pattern(t_.hessian_pattern(), rows, columns);
    t_.hessian({x, static_cast<std::size_t>(n)}, cost_factor, {lambda, static_cast<std::size_t>(m)},
               {values, static_cast<std::size_t>(nnz)});
    return all_finite(values, nnz);
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const double* x, const double* z_l,
                         const double* z_u, Ipopt::Index m, const double*, const double* lambda,
                         double, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    result_.x.assign(x, x + n);
    result_.z_lower.assign(z_l, z_l + n);
    result_.z_upper.assign(z_u, z_u + n);
    result_.lambda.assign(lambda, lambda + m);
  }

 private:
  static bool pattern(const SparsityPattern& p, Ipopt::Index* rows, Ipopt::Index* columns) {
    for (std::size_t i = 0; i < p.size(); ++i) {
      rows[i] = p[i].first;
      columns[i] = p[i].second;
    }
    return true;
  }

  const MpcTranscription& t_;
  const Iterate& start_;
  bool warm_;
  Iterate& result_;
};

// Every block of `block` entries moved one block earlier, the last block kept.
void shift_blocks(std::vector<double>& values, int block) {
  if (values.size() <= static_cast<std::size_t>(block)) return;
  std::copy(values.begin() + block, values.end(), values.begin());
}

double percentile_99(std::vector<double> values) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(0.99 * static_cast<double>(values.size())));
  return values[std::clamp<std::size_t>(rank, 1, values.size()) - 1];
}

struct MpcOptions {
  MpcSettings settings;
  int max_iterations = 30;
};

class NonlinearMpc final : public Controller {
 public:
  NonlinearMpc(const DesignContext& c, const MpcOptions& options, nlohmann::json parameters)
      : command_(c.command),
        model_(c.design_model),
        options_(options),
        parameters_(std::move(parameters)),
        trim_(c.start_trim ? *c.start_trim : trim_level_flight(c.design_model, c.airspeed_mps)),
        transcription_(c.design_model, c.elevator, options.settings, trim_),
        application_(IpoptApplicationFactory()) {
    Ipopt::OptionsList& o = *application_->Options();
    o.SetIntegerValue("print_level", 0);
    o.SetStringValue("sb", "yes");
    o.SetIntegerValue("max_iter", options.max_iterations);
    o.SetStringValue("hessian_approximation", "exact");
    o.SetNumericValue("tol", 1e-6);
    o.SetNumericValue("bound_relax_factor", 0.0);  // the limits as they are, never relaxed
    o.SetNumericValue("warm_start_bound_push", 1e-6);
    o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
    if (application_->Initialize() != Ipopt::Solve_Succeeded) {
      throw DesignError("nonlinear_mpc: Ipopt did not initialise");
    }
  }

  std::string name() const override { return "nonlinear_mpc"; }
  nlohmann::json parameters() const override { return parameters_; }
  const Command& command() const override { return *command_; }

  // The command's breakpoints and the samples k Ts, k >= 1, up to the longest manoeuvre.
  std::vector<double> breakpoints() const override {
    std::vector<double> times = command_->breakpoints();
    const double ts = options_.settings.sample_s;
    const auto samples = static_cast<long>(kMaxDurationS / ts);
    times.reserve(times.size() + static_cast<std::size_t>(samples));
    for (long k = 1; k <= samples; ++k) times.push_back(static_cast<double>(k) * ts);
    std::sort(times.begin(), times.end());
    times.erase(std::unique(times.begin(), times.end()), times.end());
    return times;
  }

  ControllerOutput evaluate(double t, const Measurement& plant, const CommandPoint&,
                            std::span<const double>, std::span<double>) const override {
    const Controls held = held_controls(sample_index(t), t, plant.state);
    Controls u{held.u_x, held.u_m};
    if (transcription_.plans_elevator()) {
      u.u_m = transcription_.pitch_acceleration(plant.state, held.u_x, held.u_m);
    }
    const Accelerations a = accelerations(model_, plant.state, u);
    return {u, Demand{a.x_ddot, a.z_ddot}};
  }

  nlohmann::json run_statistics() const override {
    double sum = 0.0;
    for (double s : solve_cpu_s_) sum += s;
    const double count = static_cast<double>(solve_cpu_s_.size());
    const double max =
        solve_cpu_s_.empty() ? 0.0 : *std::max_element(solve_cpu_s_.begin(), solve_cpu_s_.end());
    return {{"solves", solve_cpu_s_.size()},
            {"solve_cpu_mean_s", count > 0 ? sum / count : 0.0},
            {"solve_cpu_p99_s", percentile_99(solve_cpu_s_)},
            {"solve_cpu_max_s", max},
            {"solve_cpu_total_s", sum},
            {"iterations_mean", count > 0 ? static_cast<double>(iterations_) / count : 0.0},
            {"iterations_max", max_iterations_seen_},
            {"fallbacks", fallbacks_}};
  }

 private:
  // k with k Ts <= t < (k + 1) Ts, computed as the breakpoints are.
  long sample_index(double t) const {
    if (t < 0.0) throw InputError(fmt::format("nonlinear_mpc: samples from t = 0, not {}", t));
    const double ts = options_.settings.sample_s;
    auto k = static_cast<long>(std::floor(t / ts));
    if (static_cast<double>(k + 1) * ts <= t) ++k;
    if (static_cast<double>(k) * ts > t) --k;
    return k;
  }

  Controls held_controls(long k, double t, const State& state) const {
    if (k < static_cast<long>(held_.size())) return held_[static_cast<std::size_t>(k)];
    const Controls planned = plan(t, state);
    const Controls before = held_.empty() ? planned : held_.back();
    held_.resize(static_cast<std::size_t>(k) + 1, before);
    held_.back() = planned;
    return planned;
  }

  // Solves at (t, state); the first controls of the plan, or of the shifted previous plan.
  Controls plan(double t, const State& state) const {
    const bool warm = !held_.empty();
    const Controls previous =
        warm ? held_.back() : Controls{trim_.controls.u_x, transcription_.pitch_control_trim()};
    transcription_.set_problem(state, t, *command_, previous);
    Iterate start;
    if (warm) {
      start = last_;
      transcription_.shift(start.x);
      shift_blocks(start.z_lower, MpcTranscription::kBlockVariables);
      shift_blocks(start.z_upper, MpcTranscription::kBlockVariables);
      shift_blocks(start.lambda, MpcTranscription::kBlockConstraints);
    } else {
      const std::vector<Controls> hold(1, previous);
      start.x = transcription_.rollout(hold);
    }
    Ipopt::OptionsList& o = *application_->Options();
    o.SetStringValue("warm_start_init_point", warm ? "yes" : "no");
    Iterate result;
    const Ipopt::SmartPtr<Ipopt::TNLP> program =
        new MpcProgram(transcription_, start, warm, result);
    // Debian's Ipopt factorises with sequential MUMPS, whose state is global: one solve at a
    // time in the process (runs on other threads wait here).
    const std::lock_guard<std::mutex> one_at_a_time(solver_mutex());
    const double begin = thread_cpu_seconds();
    const Ipopt::ApplicationReturnStatus status = application_->OptimizeTNLP(program);
    solve_cpu_s_.push_back(thread_cpu_seconds() - begin);
    const int iterations =
        IsValid(application_->Statistics()) ? application_->Statistics()->IterationCount() : 0;
    iterations_ += iterations;
    max_iterations_seen_ = std::max(max_iterations_seen_, iterations);
    const bool solved =
        (status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level) &&
        result.x.size() == start.x.size();
    last_ = solved ? result : start;
    if (!solved) ++fallbacks_;
    return {last_.x[0], last_.x[1]};
  }

  std::shared_ptr<const Command> command_;
  ScaledModel model_;
  MpcOptions options_;
  nlohmann::json parameters_;
  TrimPoint trim_;
  // The run's plans: the transcription and Ipopt are reused from one sample to the next.
  mutable MpcTranscription transcription_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> application_;
  mutable std::vector<Controls> held_;  // (u_x, v) held over [k Ts, (k + 1) Ts)
  mutable Iterate last_;
  mutable std::vector<double> solve_cpu_s_;
  mutable long iterations_ = 0;
  mutable int max_iterations_seen_ = 0;
  mutable long fallbacks_ = 0;
};

std::unique_ptr<Controller> make_nonlinear_mpc(const DesignContext& c, const nlohmann::json& p) {
  MpcOptions options;
  MpcSettings& s = options.settings;
  s.horizon_s = p["horizon_s"].get<double>();
  s.sample_s = p["sample_s"].get<double>();
  if (s.sample_s > s.horizon_s) {
    throw ParameterError("parameters.sample_s", "longer than the horizon");
  }
  s.substeps = static_cast<int>(p["substeps"].get<double>());
  options.max_iterations = static_cast<int>(p["max_iterations"].get<double>());
  MpcWeights& w = s.weights;
  w.position = p["weight_position"].get<double>();
  w.pitch_rate = p["weight_pitch_rate"].get<double>();
  w.thrust = p["weight_thrust"].get<double>();
  w.pitch_control = p["weight_pitch_control"].get<double>();
  w.thrust_rate = p["weight_thrust_rate"].get<double>();
  w.pitch_control_rate = p["weight_pitch_control_rate"].get<double>();
  w.terminal_position = p["weight_terminal_position"].get<double>();
  w.terminal_velocity = p["weight_terminal_velocity"].get<double>();
  w.slack = p["weight_slack"].get<double>();
  s.actuator_limits = c.saturation;
  s.state_limits = c.state_limits;
  return std::make_unique<NonlinearMpc>(c, options, p);
}

ParameterSpec weight(const char* name, double value, const char* what) {
  return {.name = name,
          .default_value = value,
          .description = fmt::format("weight of {}", what),
          .minimum = 0.0,
          .maximum = 1e12};
}

ParameterList mpc_parameters() {
  const MpcWeights w;
  return {
      {.name = "horizon_s",
       .default_value = 2.0,
       .description = "prediction horizon Tp, s: the command over [t_k, t_k + Tp]",
       .minimum = 0.05,
       .maximum = 20.0},
      {.name = "sample_s",
       .default_value = 0.1,
       .description = "sampling period Ts, s: the controls are held between samples",
       .minimum = 0.01,
       .maximum = 2.0},
      {.name = "substeps",
       .default_value = 1.0,
       .description = "RK4 steps per sampling interval in the prediction",
       .minimum = 1.0,
       .maximum = 20.0},
      {.name = "max_iterations",
       .default_value = 30.0,
       .description = "Ipopt's iteration cap per solve; a solve that reaches it falls back",
       .minimum = 1.0,
       .maximum = 1000.0},
      weight("weight_position", w.position, "e_X^2 + e_Z^2 (m^2) at every node"),
      weight("weight_pitch_rate", w.pitch_rate, "theta'^2 ((rad/s)^2) at every node"),
      weight("weight_thrust", w.thrust, "(u_x - trim)^2"),
      weight("weight_pitch_control", w.pitch_control,
             "(u_m - trim)^2 (1/s^2), or (10 (elevator - trim))^2 (rad) with limited actuators"),
      weight("weight_thrust_rate", w.thrust_rate, "the step of u_x from one sample to the next"),
      weight("weight_pitch_control_rate", w.pitch_control_rate,
             "the step of the pitch control, scaled as its effort"),
      weight("weight_terminal_position", w.terminal_position, "e_X^2 + e_Z^2 at the last node"),
      weight("weight_terminal_velocity", w.terminal_velocity,
             "the velocity error ((m/s)^2) at the last node"),
      weight("weight_slack", w.slack, "the soft limits' slack, linear and squared"),
  };
}

}  // namespace

CTOL_REGISTER(ControllerRegistry,
              {.name = "nonlinear_mpc",
               .summary = "nonlinear model predictive control: multiple shooting over [t, t + Tp] "
                          "solved by Ipopt every Ts, within the actuator limits and the "
                          "specification's (soft) angle of attack and load factor",
               .parameters = mpc_parameters(),
               .make = make_nonlinear_mpc,
               .rank = 80,
               // Ipopt's linear solves (MUMPS) run on the system's BLAS.
               .counts_depend_on_blas = true});

}  // namespace ctol
