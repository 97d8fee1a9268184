#include "ctol/controllers/mpc_transcription.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"
#include "ctol/linalg/dual.hpp"

namespace ctol {
namespace {

constexpr double kInfinity = 1.0e20;  // Ipopt takes bounds beyond 1e19 as none
constexpr int kShootingRows = 6;
constexpr int kLimitRows = 4;
constexpr int kRateRow = 10;
constexpr double kElevatorInset = 1e-9;

template <class T>
using Vector6 = std::array<T, 6>;
template <class T>
using Block = std::array<T, 8>;  // (s, u_x, v)

// u_m from the pitch control v: v itself, or the moment the elevator angle v gives (affine in
// u_m at a state).
template <class T>
T pitch_acceleration_of(const ScaledModel& m, const ElevatorMap* elevator, const FlightPathOf<T>& p,
                        const T& theta_dot, const T& u_x, const T& v) {
  if (elevator == nullptr) return v;
  const T at_zero = elevator->deflection_of(m, p, theta_dot, u_x, T(0.0));
  const T slope = elevator->deflection_of(m, p, theta_dot, u_x, T(1.0)) - at_zero;
  return (v - at_zero) / slope;
}

// Eqs (6)-(8) with the controls (u_x, v).
template <class T>
Vector6<T> derivative(const ScaledModel& m, const ElevatorMap* elevator, const Vector6<T>& s,
                      const T& u_x, const T& v) {
  const FlightPathOf<T> p = flight_path_of(s[1], s[3], s[4]);
  const T u_m = pitch_acceleration_of(m, elevator, p, s[5], u_x, v);
  const AccelerationsOf<T> a = accelerations(m, p, s[5], u_x, u_m);
  return {s[1], a.x_ddot, s[3], a.z_ddot, s[5], u_m};
}

template <class T>
Vector6<T> plus(const Vector6<T>& a, double c, const Vector6<T>& b) {
  Vector6<T> r;
  for (int i = 0; i < 6; ++i) r[i] = a[i] + c * b[i];
  return r;
}

// `substeps` classical RK4 steps over `interval` with the controls held.
template <class T>
Vector6<T> shoot(const ScaledModel& m, const ElevatorMap* elevator, Vector6<T> y, const T& u_x,
                 const T& v, double interval, int substeps) {
  const double h = interval / substeps;
  for (int step = 0; step < substeps; ++step) {
    const Vector6<T> k1 = derivative(m, elevator, y, u_x, v);
    const Vector6<T> k2 = derivative(m, elevator, plus(y, 0.5 * h, k1), u_x, v);
    const Vector6<T> k3 = derivative(m, elevator, plus(y, 0.5 * h, k2), u_x, v);
    const Vector6<T> k4 = derivative(m, elevator, plus(y, h, k3), u_x, v);
    for (int i = 0; i < 6; ++i) {
      y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
  }
  return y;
}

// The angle of attack and the normal load factor n_z = L' cos(alpha) + D' sin(alpha).
template <class T>
std::array<T, 2> flight_limits(const ScaledModel& m, const ElevatorMap* elevator,
                               const Vector6<T>& s, const T& u_x, const T& v) {
  const FlightPathOf<T> p = flight_path_of(s[1], s[3], s[4]);
  const T u_m = pitch_acceleration_of(m, elevator, p, s[5], u_x, v);
  const T L = lift(m, p, s[5], u_x, u_m);
  const T D = drag(m, p.v, L);
  return {p.alpha, L * p.cos_alpha + D * p.sin_alpha};
}

template <class T>
Vector6<T> state_part(const Block<T>& z) {
  return {z[0], z[1], z[2], z[3], z[4], z[5]};
}

// The two functions of an interval's inputs (s, u_x, v): the shooting map and the limits.
struct IntervalFunctions {
  const ScaledModel& model;
  const ElevatorMap* elevator;
  double interval_s;
  int substeps;
  template <class T>
  Vector6<T> shooting(const Block<T>& z) const {
    return shoot(model, elevator, state_part(z), z[6], z[7], interval_s, substeps);
  }
  template <class T>
  std::array<T, 2> limits(const Block<T>& z) const {
    return flight_limits(model, elevator, state_part(z), z[6], z[7]);
  }
};

// The value, Jacobian and weighted Hessian of a block function f: R^8 -> R^P by forward-mode
// duals, derivatives only in the `active` inputs (those that are variables).
template <int P, class Function>
std::array<std::array<double, 8>, P> block_jacobian(const Function& f, const Block<double>& z,
                                                    const Block<int>& variable) {
  std::array<std::array<double, 8>, P> jacobian{};
  for (int a = 0; a < 8; ++a) {
    if (variable[a] < 0) continue;
    Block<Dual<double>> seeded;
    for (int i = 0; i < 8; ++i) seeded[i] = Dual<double>(z[i], i == a ? 1.0 : 0.0);
    const std::array<Dual<double>, P> r = f(seeded);
    for (int p = 0; p < P; ++p) jacobian[p][a] = r[p].derivative;
  }
  return jacobian;
}

// sum_p weights_p d^2 f_p / dz_a dz_b for a >= b: Dual<Dual<double>> with z_a seeded inside and
// z_b outside, one evaluation per pair.
template <int P, class Function>
std::array<std::array<double, 8>, 8> block_hessian(const Function& f, const Block<double>& z,
                                                   const Block<int>& variable,
                                                   const std::array<double, P>& weights) {
  using Second = Dual<Dual<double>>;
  std::array<std::array<double, 8>, 8> hessian{};
  for (int a = 0; a < 8; ++a) {
    if (variable[a] < 0) continue;
    for (int b = 0; b <= a; ++b) {
      if (variable[b] < 0) continue;
      Block<Second> seeded;
      for (int i = 0; i < 8; ++i) {
        seeded[i] =
            Second(Dual<double>(z[i], i == a ? 1.0 : 0.0), Dual<double>(i == b ? 1.0 : 0.0, 0.0));
      }
      const std::array<Second, P> r = f(seeded);
      double sum = 0.0;
      for (int p = 0; p < P; ++p) sum += weights[p] * r[p].derivative.derivative;
      hessian[a][b] = sum;
    }
  }
  return hessian;
}

}  // namespace

int MpcSettings::intervals() const {
  return std::max(1, static_cast<int>(std::lround(horizon_s / sample_s)));
}

MpcTranscription::MpcTranscription(const ScaledModel& model, std::optional<ElevatorMap> elevator,
                                   MpcSettings settings, const TrimPoint& trim)
    : model_(model),
      elevator_(std::move(elevator)),
      settings_(settings),
      trim_(trim.controls),
      elevator_mode_(settings.actuator_limits.has_value()),
      intervals_(settings.intervals()) {
  if (elevator_mode_ && !elevator_) {
    throw InputError("nonlinear_mpc: limited actuators need the design aircraft's elevator map");
  }
  trim_v_ = trim.controls.u_m;
  if (elevator_mode_) {
    v_scale_ = 0.1;
    trim_v_ = elevator_->deflection(model_, measure(trim.state), trim.controls);
  }
  build_patterns();
}

void MpcTranscription::add_square(int i, int j, double target, double weight) {
  if (weight != 0.0) squares_.push_back({i, j, target, weight});
}

void MpcTranscription::set_problem(const State& start, double t0, const Command& command,
                                   const Controls& previous) {
  using namespace state_index;
  start_ = start;
  squares_.clear();
  const MpcWeights& w = settings_.weights;
  const double g = model_.g;
  const double g2 = g * g;
  const double ts = settings_.sample_s;
  const double v_weight = 1.0 / (v_scale_ * v_scale_);
  for (int k = 0; k < intervals_; ++k) {
    const int node = k + 1;
    const CommandPoint c = scaled(command.at(t0 + node * ts), g);
    const int s = state_index(node);
    const int u = control_index(k);
    const bool last = node == intervals_;
    add_square(s + x, -1, c.x, g2 * (w.position + (last ? w.terminal_position : 0.0)));
    add_square(s + z, -1, c.z, g2 * (w.position + (last ? w.terminal_position : 0.0)));
    if (last) {
      add_square(s + x_dot, -1, c.x_dot, g2 * w.terminal_velocity);
      add_square(s + z_dot, -1, c.z_dot, g2 * w.terminal_velocity);
    }
    add_square(s + theta_dot, -1, 0.0, w.pitch_rate);
    add_square(u, -1, trim_.u_x, w.thrust);
    add_square(u + 1, -1, trim_v_, w.pitch_control * v_weight);
    if (k == 0) {
      add_square(u, -1, previous.u_x, w.thrust_rate);
      add_square(u + 1, -1, previous.u_m, w.pitch_control_rate * v_weight);
    } else {
      add_square(u, control_index(k - 1), 0.0, w.thrust_rate);
      add_square(u + 1, control_index(k - 1) + 1, 0.0, w.pitch_control_rate * v_weight);
    }
  }
  // Only the step from the previous pitch control has a bound that depends on the sample.
  previous_v_ = previous.u_m;
}

void MpcTranscription::bounds(std::span<double> x_lower, std::span<double> x_upper,
                              std::span<double> g_lower, std::span<double> g_upper) const {
  std::fill(x_lower.begin(), x_lower.end(), -kInfinity);
  std::fill(x_upper.begin(), x_upper.end(), kInfinity);
  std::fill(g_lower.begin(), g_lower.end(), -kInfinity);
  std::fill(g_upper.begin(), g_upper.end(), kInfinity);
  const PlanningLimits& s = settings_.state_limits;
  auto finite = [](double bound) { return std::clamp(bound, -kInfinity, kInfinity); };
  double step = kInfinity;
  const std::optional<ActuatorLimits>& a = settings_.actuator_limits;
  if (a && a->elevator_rate_max_radps > 0.0) {
    step = a->elevator_rate_max_radps * settings_.sample_s;
  }
  for (int k = 0; k < intervals_; ++k) {
    const int u = control_index(k);
    if (a) {
      x_lower[u] = std::max(a->thrust_to_weight_min, s.thrust_to_weight_min);
      x_upper[u] = std::min(a->thrust_to_weight_max, s.thrust_to_weight_max);
      // Inside by 1e-9 rad: the plant recovers the angle from u_m with rounding.
      x_lower[u + 1] = std::max(-a->elevator_max_rad, s.elevator_min_rad) + kElevatorInset;
      x_upper[u + 1] = std::min(a->elevator_max_rad, s.elevator_max_rad) - kElevatorInset;
    }
    x_lower[slack_index(k + 1)] = 0.0;
    const int row = kBlockConstraints * k;
    for (int i = 0; i < kShootingRows; ++i) g_lower[row + i] = g_upper[row + i] = 0.0;
    g_lower[row + 6] = finite(s.angle_of_attack_min_rad);
    g_upper[row + 7] = finite(s.angle_of_attack_max_rad);
    g_lower[row + 8] = finite(s.load_factor_min_g);
    g_upper[row + 9] = finite(s.load_factor_max_g);
    g_lower[row + kRateRow] = (k == 0 ? previous_v_ : 0.0) - step;
    g_upper[row + kRateRow] = (k == 0 ? previous_v_ : 0.0) + step;
  }
}

double MpcTranscription::cost(std::span<const double> x) const {
  double sum = 0.0;
  for (const Square& q : squares_) {
    const double r = x[q.i] - (q.j >= 0 ? x[q.j] : 0.0) - q.target;
    sum += q.weight * r * r;
  }
  const double w = settings_.weights.slack;
  for (int node = 1; node <= intervals_; ++node) {
    const double sigma = x[slack_index(node)];
    sum += w * (sigma + sigma * sigma);
  }
  return sum;
}

void MpcTranscription::cost_gradient(std::span<const double> x, std::span<double> gradient) const {
  std::fill(gradient.begin(), gradient.end(), 0.0);
  for (const Square& q : squares_) {
    const double r = x[q.i] - (q.j >= 0 ? x[q.j] : 0.0) - q.target;
    gradient[q.i] += 2.0 * q.weight * r;
    if (q.j >= 0) gradient[q.j] -= 2.0 * q.weight * r;
  }
  const double w = settings_.weights.slack;
  for (int node = 1; node <= intervals_; ++node) {
    gradient[slack_index(node)] += w * (1.0 + 2.0 * x[slack_index(node)]);
  }
}

// Variable of each input of the block (s_k, u_x,k, v_k); -1 for s_0, the measured state.
std::array<int, 8> MpcTranscription::shooting_block(int k) const {
  std::array<int, 8> block{};
  for (int i = 0; i < 6; ++i) block[i] = k == 0 ? -1 : state_index(k) + i;
  block[6] = control_index(k);
  block[7] = control_index(k) + 1;
  return block;
}

// Of the block (s_(k+1), u_x,k, v_k).
std::array<int, 8> MpcTranscription::node_block(int k) const {
  std::array<int, 8> block{};
  for (int i = 0; i < 6; ++i) block[i] = state_index(k + 1) + i;
  block[6] = control_index(k);
  block[7] = control_index(k) + 1;
  return block;
}

std::array<double, 8> MpcTranscription::block_point(std::span<const double> x,
                                                    const std::array<int, 8>& block) const {
  std::array<double, 8> z{};
  for (int i = 0; i < 8; ++i) z[i] = block[i] >= 0 ? x[block[i]] : start_[i];
  return z;
}

void MpcTranscription::constraint_values(std::span<const double> x, std::span<double> g) const {
  const ElevatorMap* elevator = elevator_mode_ ? &*elevator_ : nullptr;
  for (int k = 0; k < intervals_; ++k) {
    const Block<double> a = block_point(x, shooting_block(k));
    const Vector6<double> next =
        shoot(model_, elevator, state_part(a), a[6], a[7], settings_.sample_s, settings_.substeps);
    const int row = kBlockConstraints * k;
    const int s = state_index(k + 1);
    for (int i = 0; i < 6; ++i) g[row + i] = next[i] - x[s + i];
    const Block<double> b = block_point(x, node_block(k));
    const std::array<double, 2> limits = flight_limits(model_, elevator, state_part(b), b[6], b[7]);
    const double sigma = x[slack_index(k + 1)];
    g[row + 6] = limits[0] + sigma;
    g[row + 7] = limits[0] - sigma;
    g[row + 8] = limits[1] + sigma;
    g[row + 9] = limits[1] - sigma;
    const int v = control_index(k) + 1;
    g[row + kRateRow] = x[v] - (k == 0 ? 0.0 : x[v - kBlockVariables]);
  }
}

void MpcTranscription::mark(int row, int column) {
  const int n = variables();
  if (row < column) std::swap(row, column);
  int& position = hessian_position_[static_cast<std::size_t>(row) * n + column];
  if (position >= 0) return;
  position = static_cast<int>(hessian_pattern_.size());
  hessian_pattern_.emplace_back(row, column);
}

void MpcTranscription::add_hessian(int row, int column, double value,
                                   std::span<double> values) const {
  if (row < column) std::swap(row, column);
  values[hessian_position_[static_cast<std::size_t>(row) * variables() + column]] += value;
}

void MpcTranscription::build_patterns() {
  const int n = variables();
  hessian_position_.assign(static_cast<std::size_t>(n) * n, -1);
  for (int k = 0; k < intervals_; ++k) {
    const int row = kBlockConstraints * k;
    const std::array<int, 8> a = shooting_block(k);
    const std::array<int, 8> b = node_block(k);
    for (int i = 0; i < kShootingRows; ++i) {
      for (int c : a) {
        if (c >= 0) jacobian_pattern_.emplace_back(row + i, c);
      }
      jacobian_pattern_.emplace_back(row + i, state_index(k + 1) + i);
    }
    for (int i = 0; i < kLimitRows; ++i) {
      for (int c : b) jacobian_pattern_.emplace_back(row + 6 + i, c);
      jacobian_pattern_.emplace_back(row + 6 + i, slack_index(k + 1));
    }
    const int v = control_index(k) + 1;
    jacobian_pattern_.emplace_back(row + kRateRow, v);
    if (k > 0) jacobian_pattern_.emplace_back(row + kRateRow, v - kBlockVariables);
    for (const std::array<int, 8>& block : {a, b}) {
      for (int p : block) {
        for (int q : block) {
          if (p >= 0 && q >= 0) mark(p, q);
        }
      }
    }
    mark(slack_index(k + 1), slack_index(k + 1));
    for (int i = 0; i < 6; ++i) mark(state_index(k + 1) + i, state_index(k + 1) + i);
    if (k > 0) {
      mark(control_index(k), control_index(k - 1));
      mark(v, v - kBlockVariables);
    }
  }
}

void MpcTranscription::jacobian(std::span<const double> x, std::span<double> values) const {
  const IntervalFunctions f{model_, elevator_mode_ ? &*elevator_ : nullptr, settings_.sample_s,
                            settings_.substeps};
  auto shooting = [&](const auto& z) { return f.shooting(z); };
  auto limits = [&](const auto& z) { return f.limits(z); };
  std::size_t next = 0;
  for (int k = 0; k < intervals_; ++k) {
    const std::array<int, 8> a = shooting_block(k);
    const auto shooting_jacobian = block_jacobian<6>(shooting, block_point(x, a), a);
    for (int i = 0; i < kShootingRows; ++i) {
      for (int c = 0; c < 8; ++c) {
        if (a[c] >= 0) values[next++] = shooting_jacobian[i][c];
      }
      values[next++] = -1.0;
    }
    const std::array<int, 8> b = node_block(k);
    const auto limits_jacobian = block_jacobian<2>(limits, block_point(x, b), b);
    for (int i = 0; i < kLimitRows; ++i) {
      for (int c = 0; c < 8; ++c) values[next++] = limits_jacobian[i / 2][c];
      values[next++] = i % 2 == 0 ? 1.0 : -1.0;
    }
    values[next++] = 1.0;
    if (k > 0) values[next++] = -1.0;
  }
}

void MpcTranscription::hessian(std::span<const double> x, double cost_factor,
                               std::span<const double> multipliers,
                               std::span<double> values) const {
  std::fill(values.begin(), values.end(), 0.0);
  for (const Square& q : squares_) {
    add_hessian(q.i, q.i, 2.0 * cost_factor * q.weight, values);
    if (q.j < 0) continue;
    add_hessian(q.j, q.j, 2.0 * cost_factor * q.weight, values);
    add_hessian(q.i, q.j, -2.0 * cost_factor * q.weight, values);
  }
  const IntervalFunctions f{model_, elevator_mode_ ? &*elevator_ : nullptr, settings_.sample_s,
                            settings_.substeps};
  auto shooting = [&](const auto& z) { return f.shooting(z); };
  auto limits = [&](const auto& z) { return f.limits(z); };
  for (int k = 0; k < intervals_; ++k) {
    add_hessian(slack_index(k + 1), slack_index(k + 1), 2.0 * cost_factor * settings_.weights.slack,
                values);
    const int row = kBlockConstraints * k;
    std::array<double, 6> shooting_weights{};
    for (int i = 0; i < 6; ++i) shooting_weights[i] = multipliers[row + i];
    const std::array<int, 8> a = shooting_block(k);
    const auto h = block_hessian<6>(shooting, block_point(x, a), a, shooting_weights);
    const std::array<int, 8> b = node_block(k);
    const std::array<double, 2> limit_weights = {multipliers[row + 6] + multipliers[row + 7],
                                                 multipliers[row + 8] + multipliers[row + 9]};
    const auto l = block_hessian<2>(limits, block_point(x, b), b, limit_weights);
    for (int p = 0; p < 8; ++p) {
      for (int q = 0; q <= p; ++q) {
        if (a[p] >= 0 && a[q] >= 0) add_hessian(a[p], a[q], h[p][q], values);
        add_hessian(b[p], b[q], l[p][q], values);
      }
    }
  }
}

State MpcTranscription::step(const State& state, double u_x, double v) const {
  const ElevatorMap* elevator = elevator_mode_ ? &*elevator_ : nullptr;
  Vector6<double> s;
  for (int i = 0; i < 6; ++i) s[i] = state[i];
  const Vector6<double> next =
      shoot(model_, elevator, s, u_x, v, settings_.sample_s, settings_.substeps);
  State out;
  for (int i = 0; i < 6; ++i) out[i] = next[i];
  return out;
}

double MpcTranscription::pitch_acceleration(const State& state, double u_x, double v) const {
  const ElevatorMap* elevator = elevator_mode_ ? &*elevator_ : nullptr;
  const FlightPath p = flight_path(state);
  return pitch_acceleration_of(model_, elevator, p, state[state_index::theta_dot], u_x, v);
}

std::vector<double> MpcTranscription::rollout(std::span<const Controls> controls) const {
  std::vector<double> x(static_cast<std::size_t>(variables()), 0.0);
  State s = start_;
  for (int k = 0; k < intervals_; ++k) {
    const Controls& c = controls[static_cast<std::size_t>(std::min<int>(k, controls.size() - 1))];
    x[control_index(k)] = c.u_x;
    x[control_index(k) + 1] = c.u_m;
    s = step(s, c.u_x, c.u_m);
    for (int i = 0; i < 6; ++i) x[state_index(k + 1) + i] = s[i];
  }
  return x;
}

void MpcTranscription::shift(std::vector<double>& x) const {
  if (intervals_ < 2) return;
  std::copy(x.begin() + kBlockVariables, x.end(), x.begin());
  const int last = intervals_ - 1;
  State before;
  for (int i = 0; i < 6; ++i) before[i] = x[state_index(last) + i];
  const State after = step(before, x[control_index(last)], x[control_index(last) + 1]);
  for (int i = 0; i < 6; ++i) x[state_index(last + 1) + i] = after[i];
}

}  // namespace ctol
