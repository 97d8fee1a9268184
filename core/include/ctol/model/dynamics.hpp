// The scaled longitudinal equations of motion, eqs (6)-(10).
//
// State (x, x', z, z', theta, theta') with x = X/g, z = Z/g (z up, as eqs (2) and (7) need; the
// printed z = -Z/g is a slip), time in seconds. So x is in s^2, x' = X'/g in s, x'' = X''/g in g.
#pragma once

#include <cmath>

#include <Eigen/Core>

#include "ctol/model/aircraft.hpp"

namespace ctol {

using State = Eigen::Matrix<double, 6, 1>;

namespace state_index {
inline constexpr int x = 0, x_dot = 1, z = 2, z_dot = 3, theta = 4, theta_dot = 5;
}

// Scaled thrust u_x = T/(m g) and pitch acceleration u_m = M/I_y (1/s^2).
struct Controls {
  double u_x = 0.0;
  double u_m = 0.0;
};

// Eqs (6)-(10) are written once, as templates on the number type: double for the simulation,
// Dual (dual.hpp) where a controller needs exact derivatives of the model. The double versions
// below are the same functions.

// Speed, flight-path angle and angle of attack of a velocity (x', z') and pitch:
// v = |(x', z')|, gamma, alpha = theta - gamma, with the sines and cosines the equations use.
// v > 0 is the caller's to check.
template <class T>
struct FlightPathOf {
  T v{};
  T gamma{};
  T alpha{};
  T sin_gamma{}, cos_gamma{1.0}, sin_alpha{}, cos_alpha{1.0}, sin_theta{}, cos_theta{1.0};
};
using FlightPath = FlightPathOf<double>;

// sin alpha and cos alpha of a path whose gamma and theta terms are set, alpha = theta - gamma.
template <class T>
void set_angle_of_attack_terms(FlightPathOf<T>& p) {
  p.sin_alpha = p.sin_theta * p.cos_gamma - p.cos_theta * p.sin_gamma;
  p.cos_alpha = p.cos_theta * p.cos_gamma + p.sin_theta * p.sin_gamma;
}

// One sine and cosine per path: theta's, which (6)-(7) need; alpha's follow from theta's and
// gamma's (cos gamma = x'/v, sin gamma = z'/v) by the angle-difference identities. The lift (9)
// is linear in alpha itself, so gamma's atan2 stays.
template <class T>
FlightPathOf<T> flight_path_of(const T& x_dot, const T& z_dot, const T& theta) {
  using std::atan2, std::cos, std::sin, std::sqrt;
  FlightPathOf<T> p;
  p.v = sqrt(x_dot * x_dot + z_dot * z_dot);
  p.cos_gamma = x_dot / p.v;
  p.sin_gamma = z_dot / p.v;
  p.gamma = atan2(z_dot, x_dot);
  p.alpha = theta - p.gamma;
  p.sin_theta = sin(theta);
  p.cos_theta = cos(theta);
  set_angle_of_attack_terms(p);
  return p;
}

// The flight path of a state. Throws TransformError (with the state) when v <= 0, where gamma
// is undefined.
FlightPath flight_path(const State& state);

// The part of the lift (9) that does not depend on the controls:
// a_l v^2 (1 + c alpha) - K1 cos(gamma) - (K2/m) v theta'.
template <class T>
T lift_without_controls(const ScaledModel& m, const FlightPathOf<T>& p, const T& theta_dot) {
  return m.a_l * p.v * p.v * (1.0 + m.c * p.alpha) - m.K1 * p.cos_gamma -
         m.K2_over_m * p.v * theta_dot;
}

// Dimensionless lift L' = L/(m g), eq (9).
template <class T>
T lift(const ScaledModel& m, const FlightPathOf<T>& p, const T& theta_dot, const T& u_x,
       const T& u_m) {
  return lift_without_controls(m, p, theta_dot) + m.eps * u_m - m.K1 * u_x * p.sin_alpha;
}
inline double lift(const ScaledModel& model, const FlightPath& path, double theta_dot,
                   const Controls& controls) {
  return lift(model, path, theta_dot, controls.u_x, controls.u_m);
}

// Dimensionless drag D' = D/(m g), eq (10) in its compact form D' = a_d v^2 + (K3/v^2) L'^2
// (eq (5) scaled; tests/test_dynamics.cpp shows it equals the printed expansion).
template <class T>
T drag(const ScaledModel& m, const T& v, const T& lift) {
  return m.a_d * v * v + m.K3 / (v * v) * lift * lift;
}

// The printed expansion of eq (10), kept only to prove the compact form above.
double drag_expanded_eq10(const ScaledModel& model, const FlightPath& path, double theta_dot,
                          const Controls& controls);

// Accelerations (x'', z'') of eqs (6)-(7).
template <class T>
struct AccelerationsOf {
  T x_ddot{};
  T z_ddot{};
};
using Accelerations = AccelerationsOf<double>;

// Eqs (6)-(7) on a flight path (whose theta terms are the state's).
template <class T>
AccelerationsOf<T> accelerations(const ScaledModel& m, const FlightPathOf<T>& p, const T& theta_dot,
                                 const T& u_x, const T& u_m) {
  const T L = lift(m, p, theta_dot, u_x, u_m);
  const T D = drag(m, p.v, L);
  return {-D * p.cos_gamma - L * p.sin_gamma + u_x * p.cos_theta,
          -D * p.sin_gamma + L * p.cos_gamma + u_x * p.sin_theta - 1.0};
}
Accelerations accelerations(const ScaledModel& model, const State& state, const Controls& controls);

// d/dt of the state, eqs (6)-(8); the second form for a state whose flight path is known.
State state_derivative(const ScaledModel& model, const State& state, const Controls& controls);
State state_derivative(const ScaledModel& model, const State& state, const FlightPath& path,
                       const Controls& controls);

// What a controller measures of the plant at an instant: its state and the flight path (speed,
// flight-path angle, angle of attack) of that state, computed once and shared by the controller
// and the plant's equations. measure() throws TransformError where v <= 0.
struct Measurement {
  State state;
  FlightPath path;
};
Measurement measure(const State& state);

// Conversions between the scaled state and SI (X, X', Z, Z' in m and m/s; angles unchanged).
State state_from_si(const State& si, double g);
State state_to_si(const State& scaled, double g);

}  // namespace ctol
