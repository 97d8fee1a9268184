#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "ctol/foundation/errors.hpp"
#include "ctol/simulation/ode_integrator.hpp"

using ctol::OdeMethod;
using ctol::OdeOptions;

namespace {

// Outputs t0, t0 + dt, ..., t0 + count*dt, computed by multiplication so none drifts.
std::vector<double> output_grid(double t0, double dt, int count) {
  std::vector<double> times;
  for (int i = 0; i <= count; ++i) times.push_back(t0 + i * dt);
  return times;
}

// Largest error weighted as in the SUNDIALS examples: |y - ref| / (rtol |ref| + atol), over all
// components and outputs, with the time where it occurs. <= 1 means "matched to 1e-8" (the states
// here are of order 1, so atol = rtol).
struct WeightedError {
  double rtol = 1e-8;
  double atol = 1e-8;
  double worst = 0.0;
  double worst_time = 0.0;
  int outputs = 0;

  void add(double t, std::span<const double> y, std::span<const double> ref) {
    REQUIRE(y.size() == ref.size());
    for (std::size_t i = 0; i < y.size(); ++i) {
      const double e = std::abs(y[i] - ref[i]) / (rtol * std::abs(ref[i]) + atol);
      if (!(e <= worst)) {  // also records a NaN
        worst = e;
        worst_time = t;
      }
    }
    ++outputs;
  }
};

void require_matched(const WeightedError& error, int expected_outputs) {
  INFO("worst weighted error " << error.worst << " at t = " << error.worst_time);
  CHECK(error.outputs == expected_outputs);
  CHECK(error.worst <= 1.0);
}

// y'' + 2 zeta w y' + w^2 y = 0 with y(0) = x0, y'(0) = v0, underdamped: {y, y'} at time t.
std::array<double, 2> damped_oscillator(double w, double zeta, double x0, double v0, double t) {
  const double sigma = zeta * w;
  const double wd = w * std::sqrt(1.0 - zeta * zeta);
  const double decay = std::exp(-sigma * t);
  const double c = std::cos(wd * t);
  const double s = std::sin(wd * t);
  return {decay * (x0 * c + (v0 + sigma * x0) / wd * s),
          decay * (v0 * c - (w * w * x0 + sigma * v0) / wd * s)};
}

// A 6-state linear system with a dense Jacobian and a closed form: three damped oscillators
// z (pairs of position, rate) seen through a Householder reflection y = H z (H = H^-1 = H^T).
struct SixStateSystem {
  static constexpr std::size_t n = 6;
  std::array<double, 3> w{1.0, 2.3, 0.7};
  std::array<double, 3> zeta{0.02, 0.05, 0.1};
  std::array<double, n> z0{1.0, 0.0, -0.5, 0.3, 0.2, -0.1};
  std::array<double, n> v{1.0, -2.0, 0.5, 1.5, -1.0, 0.25};  // reflection direction
  double v_norm2 = 0.0;

  SixStateSystem() {
    for (double vi : v) v_norm2 += vi * vi;
  }

  void reflect(std::span<const double> in, std::span<double> out) const {
    double dot = 0.0;
    for (std::size_t i = 0; i < n; ++i) dot += v[i] * in[i];
    const double k = 2.0 * dot / v_norm2;
    for (std::size_t i = 0; i < n; ++i) out[i] = in[i] - k * v[i];
  }

  void rhs(std::span<const double> y, std::span<double> dydt) const {
    std::array<double, n> z{};
    std::array<double, n> dz{};
    reflect(y, z);
    for (std::size_t k = 0; k < 3; ++k) {
      dz[2 * k] = z[2 * k + 1];
      dz[2 * k + 1] = -w[k] * w[k] * z[2 * k] - 2.0 * zeta[k] * w[k] * z[2 * k + 1];
    }
    reflect(dz, dydt);
  }

  std::array<double, n> initial_state() const {
    std::array<double, n> y{};
    reflect(z0, y);
    return y;
  }

  std::array<double, n> exact(double t) const {
    std::array<double, n> z{};
    for (std::size_t k = 0; k < 3; ++k) {
      const auto pair = damped_oscillator(w[k], zeta[k], z0[2 * k], z0[2 * k + 1], t);
      z[2 * k] = pair[0];
      z[2 * k + 1] = pair[1];
    }
    std::array<double, n> y{};
    reflect(z, y);
    return y;
  }
};

// BDF (order <= 5) takes ~5x the steps of Adams on these smooth oscillatory problems and its global
// error at rtol 1e-10 reaches 3e-8 to 6e-8 over 10 s to 30 s, so it gets one decade more.
// ARKODE's outputs between steps come from its interpolant of degree <= 5; it gets one decade more.
OdeOptions options_for(OdeMethod method) {
  OdeOptions options;
  options.method = method;
  if (method == OdeMethod::bdf) options.relative_tolerance = 1e-11;
  if (method == OdeMethod::arkode_erk) options.relative_tolerance = 1e-11;
  return options;
}

const char* method_name(OdeMethod method) {
  switch (method) {
    case OdeMethod::adams:
      return "adams";
    case OdeMethod::bdf:
      return "bdf";
    case OdeMethod::arkode_erk:
      return "arkode_erk";
    case OdeMethod::dop853:
      return "dop853";
    case OdeMethod::verner7:
      return "verner7";
  }
  return "?";
}

// What a failure message of each method starts with, and its flag for a failing f.
std::string failure_prefix(OdeMethod method) {
  if (method == OdeMethod::arkode_erk) return "ARKODE failed at t = ";
  if (method == OdeMethod::dop853) return "DOP853 failed at t = ";
  if (method == OdeMethod::verner7) return "VERNER7 failed at t = ";
  return "CVODE failed at t = ";
}
std::string rhs_failure_flag(OdeMethod method) {
  if (method == OdeMethod::arkode_erk) return "ARK_RHSFUNC_FAIL";
  if (method == OdeMethod::dop853 || method == OdeMethod::verner7) return "RHS_NONFINITE";
  return "CV_RHSFUNC_FAIL";
}
bool is_cvode(OdeMethod method) {
  return method == OdeMethod::adams || method == OdeMethod::bdf;
}

// The number after the first occurrence of `key` in `text` (NaN if absent).
double number_after(const std::string& text, const std::string& key) {
  const auto at = text.find(key);
  if (at == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
  return std::stod(text.substr(at + key.size()));
}

struct ProbeError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace

TEST_CASE("ode: damped oscillator matches the closed form", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  const double w = 2.0, zeta = 0.1, t0 = 2.0;  // t0 != 0 so the shift is exercised
  const std::vector<double> y0{1.0, -0.5};
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -w * w * y[0] - 2.0 * zeta * w * y[1];
  };
  const auto times = output_grid(t0, 0.01, 2000);
  WeightedError error;
  bool saw_initial_state = false;
  auto observer = [&](double t, std::span<const double> y) {
    if (t == t0) saw_initial_state = y[0] == y0[0] && y[1] == y0[1];
    const auto ref = damped_oscillator(w, zeta, y0[0], y0[1], t - t0);
    error.add(t, y, ref);
  };
  const auto stats = ctol::integrate_ode(2, f, t0, y0, times, {}, observer, options_for(method));
  require_matched(error, static_cast<int>(times.size()));
  CHECK(saw_initial_state);
  CHECK(stats.steps > 0);
  CHECK(stats.restarts == 0);
}

TEST_CASE("ode: forced linear system matches the closed form", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  // x1'' = -w^2 x1 + F cos(W t) from rest; x3' = -a x3 + sin(W t).
  const double w = 3.0, big_w = 1.3, force = 2.0, a = 0.8, x30 = 0.4;
  auto f = [&](double t, std::span<const double> x, std::span<double> dxdt) {
    dxdt[0] = x[1];
    dxdt[1] = -w * w * x[0] + force * std::cos(big_w * t);
    dxdt[2] = -a * x[2] + std::sin(big_w * t);
  };
  auto exact = [&](double t) {
    const double k = force / (w * w - big_w * big_w);
    const double d = a * a + big_w * big_w;
    return std::array<double, 3>{k * (std::cos(big_w * t) - std::cos(w * t)),
                                 k * (-big_w * std::sin(big_w * t) + w * std::sin(w * t)),
                                 (x30 + big_w / d) * std::exp(-a * t) +
                                     (a * std::sin(big_w * t) - big_w * std::cos(big_w * t)) / d};
  };
  const std::vector<double> x0{0.0, 0.0, x30};
  const auto times = output_grid(0.0, 0.01, 3000);
  WeightedError error;
  auto observer = [&](double t, std::span<const double> x) { error.add(t, x, exact(t)); };
  ctol::integrate_ode(3, f, 0.0, x0, times, {}, observer, options_for(method));
  require_matched(error, static_cast<int>(times.size()));
}

TEST_CASE("ode: 6-state system over 120 s at 12000 outputs matches the closed form", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  const SixStateSystem system;
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) { system.rhs(y, dydt); };
  const auto y0 = system.initial_state();
  const auto times = output_grid(0.0, 0.01, 12000);
  WeightedError error;
  auto observer = [&](double t, std::span<const double> y) { error.add(t, y, system.exact(t)); };
  const auto stats =
      ctol::integrate_ode(SixStateSystem::n, f, 0.0, y0, times, {}, observer, options_for(method));
  require_matched(error, static_cast<int>(times.size()));
  INFO("steps " << stats.steps << ", f calls " << stats.rhs_evaluations);
  CHECK(stats.steps < 120000);  // CVODE's own step size, not one step per output or less
}

TEST_CASE("ode: a jump in f at a breakpoint matches the closed form", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  // On the output grid, and between two outputs.
  const double jump = GENERATE(1.0, 1.005);
  INFO(method_name(method) << ", jump at " << jump);
  const double a = 1.5, x0 = 2.0;
  // x' = -a x + u, p'' = u with the step u = 1 from t = jump (right-continuous, as documented).
  auto u = [&](double t) { return t >= jump ? 1.0 : 0.0; };
  int calls_at_jump = 0;
  int calls_at_end = 0;
  const auto times = output_grid(0.0, 0.01, 300);
  auto f = [&](double t, std::span<const double> y, std::span<double> dydt) {
    calls_at_jump += t == jump;
    calls_at_end += t == times.back();
    dydt[0] = -a * y[0] + u(t);
    dydt[1] = y[2];
    dydt[2] = u(t);
  };
  auto exact = [&](double t) {
    if (t <= jump) return std::array<double, 3>{x0 * std::exp(-a * t), 0.0, 0.0};
    const double s = t - jump;
    const double e = std::exp(-a * s);
    return std::array<double, 3>{x0 * std::exp(-a * jump) * e + (1.0 - e) / a, 0.5 * s * s, s};
  };
  const std::vector<double> y0{x0, 0.0, 0.0};
  const std::vector<double> breakpoints{jump};
  WeightedError error;
  auto observer = [&](double t, std::span<const double> y) { error.add(t, y, exact(t)); };
  const auto stats =
      ctol::integrate_ode(3, f, 0.0, y0, times, breakpoints, observer, options_for(method));
  require_matched(error, static_cast<int>(times.size()));
  CHECK(stats.restarts == 1);
  // f(jump) is the restart's (CVODE 6.4: once). The steps before the jump, which CVODE often
  // ends exactly on it, see the double below it; without that they failed ~25 error tests here.
  CHECK(calls_at_jump >= 1);
  CHECK(calls_at_jump <= 2);
  CHECK(calls_at_end == 0);

  // Without the breakpoint CVODE has to find the jump by error-test failures; no restart.
  const auto blind = ctol::integrate_ode(3, f, 0.0, y0, times, {}, {}, options_for(method));
  CHECK(blind.restarts == 0);
}

TEST_CASE("ode: only breakpoints inside (t0, last output) restart the integrator", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double t, std::span<const double>, std::span<double> dydt) {
    dydt[0] = std::floor(t);  // jumps at every integer; y = sum over whole units
  };
  const std::vector<double> y0{0.0};
  const auto times = output_grid(0.0, 0.25, 12);  // to t = 3
  // Before t0, at t0, inside (1, 2), at the last output and beyond it.
  const std::vector<double> breakpoints{-1.0, 0.0, 1.0, 2.0, 3.0, 10.0};
  double y_end = std::numeric_limits<double>::quiet_NaN();
  auto observer = [&](double, std::span<const double> y) { y_end = y[0]; };
  const auto stats =
      ctol::integrate_ode(1, f, 0.0, y0, times, breakpoints, observer, options_for(method));
  CHECK(stats.restarts == 2);
  CHECK(y_end == Approx(0.0 + 1.0 + 2.0).epsilon(1e-12));
}

TEST_CASE("ode: times within roundoff of a breakpoint do not upset the integrator", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double t, std::span<const double>, std::span<double> dydt) {
    dydt[0] = t >= 1.0 ? 1.0 : 0.0;
  };
  const std::vector<double> y0{0.0};
  const double just_after_one = std::nextafter(1.0, 2.0);
  const std::vector<double> times{0.0, 0.5, just_after_one, 2.0};
  const std::vector<double> breakpoints{std::nextafter(0.0, 1.0), 1.0, std::nextafter(2.0, 0.0)};
  std::vector<double> seen;
  auto observer = [&](double t, std::span<const double> y) {
    seen.push_back(t);
    seen.push_back(y[0]);
  };
  REQUIRE_NOTHROW(
      ctol::integrate_ode(1, f, 0.0, y0, times, breakpoints, observer, options_for(method)));
  REQUIRE(seen.size() == 8);
  CHECK(seen[4] == just_after_one);
  CHECK(seen[5] == Approx(0.0).margin(1e-12));
  CHECK(seen[7] == Approx(1.0).epsilon(1e-10));
}

TEST_CASE("ode: statistics count every call of f, summed over restarts", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  long calls = 0;
  auto f = [&](double t, std::span<const double> y, std::span<double> dydt) {
    ++calls;
    dydt[0] = y[1];
    dydt[1] = -y[0] + (t >= 2.0 ? 1.0 : 0.0);
  };
  const std::vector<double> y0{1.0, 0.0};
  const std::vector<double> breakpoints{2.0, 3.5};
  const auto stats = ctol::integrate_ode(2, f, 0.0, y0, output_grid(0.0, 0.1, 50), breakpoints, {},
                                         options_for(method));
  CHECK(stats.rhs_evaluations == calls);
  CHECK(stats.restarts == 2);
  CHECK(stats.steps > 0);
  if (is_cvode(method)) {
    CHECK(stats.nonlinear_iterations >= stats.steps);
    CHECK(stats.linear_solver_setups > 0);  // Newton with the dense solver, Adams included
    CHECK(stats.jacobian_evaluations > 0);  // by difference quotients
  } else {
    CHECK(stats.jacobian_evaluations == 0);  // explicit: f only
  }
}

TEST_CASE("ode: max_step bounds the step size", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = -y[0]; };
  const std::vector<double> y0{1.0};
  const std::vector<double> times{0.0, 1.0};
  OdeOptions options = options_for(method);
  options.max_step = 1e-3;
  const auto stats = ctol::integrate_ode(1, f, 0.0, y0, times, {}, {}, options);
  CHECK(stats.steps >= 1000);
}

TEST_CASE("ode: an exception thrown in f comes out unchanged", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    if (t >= 0.5) throw ProbeError("probe at t >= 0.5");
    dydt[0] = -y[0];
  };
  const std::vector<double> y0{1.0};
  double last_output = -1.0;
  auto observer = [&](double t, std::span<const double>) { last_output = t; };
  try {
    ctol::integrate_ode(1, f, 0.0, y0, output_grid(0.0, 0.01, 100), {}, observer,
                        options_for(method));
    FAIL("no exception");
  } catch (const ProbeError& e) {
    CHECK(std::string(e.what()) == "probe at t >= 0.5");
  }
  CHECK(last_output < 0.5);
}

TEST_CASE("ode: an observer that throws stops the run", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  long calls_at_throw = -1;
  long calls = 0;
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) {
    ++calls;
    dydt[0] = -y[0];
  };
  int observed = 0;
  auto observer = [&](double t, std::span<const double>) {
    ++observed;
    if (t >= 0.3) {
      calls_at_throw = calls;
      throw ProbeError("diverged");
    }
  };
  const std::vector<double> y0{1.0};
  CHECK_THROWS_AS(ctol::integrate_ode(1, f, 0.0, y0, output_grid(0.0, 0.1, 10), {}, observer,
                                      options_for(method)),
                  ProbeError);
  CHECK(observed == 4);  // 0, 0.1, 0.2, 0.3
  CHECK(calls == calls_at_throw);
}

TEST_CASE("ode: a NaN from f is a SimulationError naming the time", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double t, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = -y[0];
    dydt[1] = t >= 0.5 ? std::numeric_limits<double>::quiet_NaN() : 1.0;
  };
  const std::vector<double> y0{1.0, 0.0};
  const auto times = output_grid(0.0, 0.01, 100);

  SECTION("restarted at 0.5, so the run stops exactly there") {
    const std::vector<double> breakpoints{0.5};
    try {
      ctol::integrate_ode(2, f, 0.0, y0, times, breakpoints, {}, options_for(method));
      FAIL("no exception");
    } catch (const ctol::SimulationError& e) {
      const std::string message = e.what();
      INFO(message);
      CHECK(number_after(message, failure_prefix(method)) == 0.5);
      if (is_cvode(method)) CHECK_THAT(message, Catch::Matchers::Contains("(CV_"));
      CHECK_THAT(message, Catch::Matchers::Contains("non-finite dydt[1] = nan at t = 0.5"));
      CHECK_THAT(message, Catch::Matchers::Contains("state y = [0.606530659"));  // e^-0.5
    }
  }
  SECTION("no breakpoint: the time reached is the last good step before 0.5") {
    try {
      ctol::integrate_ode(2, f, 0.0, y0, times, {}, {}, options_for(method));
      FAIL("no exception");
    } catch (const ctol::SimulationError& e) {
      const std::string message = e.what();
      INFO(message);
      const double reached = number_after(message, failure_prefix(method));
      CHECK(reached > 0.3);
      // ARKODE reports the time of the failing stage, t_n + c_i h, which may lie past 0.5.
      CHECK(reached <= (method == OdeMethod::arkode_erk ? 0.51 : 0.5));
      CHECK_THAT(message, Catch::Matchers::Contains(rhs_failure_flag(method)));
      CHECK(number_after(message, "nan at t = ") >= 0.5);
    }
  }
}

TEST_CASE("ode: an entry of dydt left unwritten is a SimulationError", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = -y[0]; };
  const std::vector<double> y0{1.0, 1.0};
  const std::vector<double> times{0.0, 1.0};
  CHECK_THROWS_WITH(ctol::integrate_ode(2, f, 0.0, y0, times, {}, {}, options_for(method)),
                    Catch::Matchers::Contains("dydt[1] = nan"));
}

TEST_CASE("ode: a finite-time blow-up is a SimulationError", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  // y' = y^2, y(0) = 1: y = 1 / (1 - t) escapes at t = 1.
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = y[0] * y[0]; };
  const std::vector<double> y0{1.0};
  const std::vector<double> times{0.0, 2.0};
  CHECK_THROWS_AS(ctol::integrate_ode(1, f, 0.0, y0, times, {}, {}, options_for(method)),
                  ctol::SimulationError);
}

TEST_CASE("ode: too many steps between outputs is a SimulationError with the state", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::adams, OdeMethod::bdf, OdeMethod::arkode_erk,
                                    OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  auto f = [](double, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -y[0];
  };
  const std::vector<double> y0{1.0, 0.0};
  const std::vector<double> times{0.0, 100.0};
  OdeOptions options = options_for(method);
  options.max_steps_between_outputs = 5;
  try {
    ctol::integrate_ode(2, f, 0.0, y0, times, {}, {}, options);
    FAIL("no exception");
  } catch (const ctol::SimulationError& e) {
    const std::string message = e.what();
    INFO(message);
    CHECK_THAT(message, Catch::Matchers::Contains("TOO_MUCH_WORK"));
    CHECK_THAT(message, Catch::Matchers::Contains("state y = ["));
    const double reached = number_after(message, failure_prefix(method));
    CHECK(reached > 0.0);
    CHECK(reached < 100.0);
  }
}

TEST_CASE("ode: bad inputs are InputErrors", "[ode]") {
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = -y[0]; };
  const std::vector<double> y0{1.0};
  const std::vector<double> times{0.0, 1.0};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  using ctol::InputError;
  using ctol::integrate_ode;

  CHECK_THROWS_AS(integrate_ode(0, f, 0.0, {}, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(2, f, 0.0, y0, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, {}, 0.0, y0, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, nan, y0, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, std::vector<double>{nan}, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, std::vector<double>{inf}, times, {}, {}), InputError);
  // Output times: empty, not increasing, repeated, before t0, not finite.
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, {}, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, std::vector<double>{0.0, 2.0, 1.0}, {}, {}),
                  InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, std::vector<double>{0.0, 1.0, 1.0}, {}, {}),
                  InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.5, y0, times, {}, {}), InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, std::vector<double>{0.0, nan}, {}, {}), InputError);
  // Breakpoints: not increasing, not finite.
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, times, std::vector<double>{0.5, 0.2}, {}),
                  InputError);
  CHECK_THROWS_AS(integrate_ode(1, f, 0.0, y0, times, std::vector<double>{nan}, {}), InputError);

  auto with = [&](auto change) {
    OdeOptions options;
    change(options);
    return integrate_ode(1, f, 0.0, y0, times, {}, {}, options);
  };
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.relative_tolerance = 0.0; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.relative_tolerance = -1e-6; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.relative_tolerance = 1.0; }), InputError);
  CHECK_THROWS_AS(with([&](OdeOptions& o) { o.relative_tolerance = nan; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.absolute_tolerance = 0.0; }), InputError);
  CHECK_THROWS_AS(with([&](OdeOptions& o) { o.absolute_tolerance = inf; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.max_steps_between_outputs = 0; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.max_step = -1.0; }), InputError);
  CHECK_THROWS_AS(with([&](OdeOptions& o) { o.max_step = nan; }), InputError);
  // The messages say what is wrong.
  CHECK_THROWS_WITH(integrate_ode(2, f, 0.0, y0, times, {}, {}),
                    Catch::Matchers::Contains("y0 has 1 entries, the dimension is 2"));
  // And a good call after all that still works.
  CHECK_NOTHROW(with([](OdeOptions&) {}));
}

TEST_CASE("ode: every ARKODE table matches the closed form", "[ode]") {
  const ctol::ErkTable table =
      GENERATE(ctol::ErkTable::dormand_prince_7_4_5, ctol::ErkTable::fehlberg_13_7_8);
  OdeOptions options = options_for(OdeMethod::arkode_erk);
  options.erk_table = table;
  INFO(ctol::describe(options));
  const SixStateSystem system;
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) { system.rhs(y, dydt); };
  const auto y0 = system.initial_state();
  const auto times = output_grid(0.0, 0.01, 3000);
  WeightedError error;
  auto observer = [&](double t, std::span<const double> y) { error.add(t, y, system.exact(t)); };
  ctol::integrate_ode(SixStateSystem::n, f, 0.0, y0, times, {}, observer, options);
  require_matched(error, static_cast<int>(times.size()));
}

TEST_CASE("ode: DOP853 dense output between its steps matches the closed form", "[ode]") {
  // Outputs 100x denser than the steps, so nearly every output comes from the 7th-order
  // interpolant; the dimension 2 takes the general (dynamic-size) path, 6 the fixed-size one.
  const double w = 1.7, zeta = 0.03;
  const std::vector<double> y0{0.4, 1.1};
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -w * w * y[0] - 2.0 * zeta * w * y[1];
  };
  const auto times = output_grid(0.0, 0.001, 20000);
  WeightedError error;
  auto observer = [&](double t, std::span<const double> y) {
    error.add(t, y, damped_oscillator(w, zeta, y0[0], y0[1], t));
  };
  const auto stats =
      ctol::integrate_ode(2, f, 0.0, y0, times, {}, observer, options_for(OdeMethod::dop853));
  require_matched(error, static_cast<int>(times.size()));
  INFO("steps " << stats.steps);
  CHECK(stats.steps * 20 < static_cast<long>(times.size()));
}

TEST_CASE("ode: DOP853 converges like an 8th-order method", "[ode]") {
  // The global error at the end of 20 s of the damped oscillator falls by about 10^(8/8) = 10x per
  // decade of tolerance (Hairer's step control gives error ~ tol); at least 30x over 3 decades.
  const double w = 2.0, zeta = 0.1;
  const std::vector<double> y0{1.0, -0.5};
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -w * w * y[0] - 2.0 * zeta * w * y[1];
  };
  const std::vector<double> times{0.0, 20.0};
  auto end_error = [&](double rtol) {
    OdeOptions options = options_for(OdeMethod::dop853);
    options.relative_tolerance = rtol;
    options.absolute_tolerance = rtol;
    double y_end = 0.0;
    auto observer = [&](double, std::span<const double> y) { y_end = y[0]; };
    ctol::integrate_ode(2, f, 0.0, y0, times, {}, observer, options);
    return std::abs(y_end - damped_oscillator(w, zeta, y0[0], y0[1], 20.0)[0]);
  };
  const double loose = end_error(1e-6), tight = end_error(1e-9);
  INFO("error at rtol 1e-6: " << loose << ", at 1e-9: " << tight);
  CHECK(tight < 1e-8);
  CHECK(loose > 30.0 * tight);
}

TEST_CASE("ode: CVODE order and setup options keep the closed form", "[ode]") {
  OdeOptions options;
  options.max_order = GENERATE(1, 5, 12);
  options.linear_solver_setup_frequency = GENERATE(0, 1, 50);
  options.jacobian_evaluation_frequency = GENERATE(0, 200);
  if (options.max_order == 1) options.relative_tolerance = 1e-12;  // backward Euler-like: slow
  INFO(ctol::describe(options));
  const double w = 2.0, zeta = 0.1;
  const std::vector<double> y0{1.0, -0.5};
  auto f = [&](double, std::span<const double> y, std::span<double> dydt) {
    dydt[0] = y[1];
    dydt[1] = -w * w * y[0] - 2.0 * zeta * w * y[1];
  };
  const auto times = output_grid(0.0, 0.01, options.max_order == 1 ? 100 : 1000);
  WeightedError error;
  if (options.max_order == 1) error.rtol = error.atol = 1e-6;  // first order: the loosest check
  auto observer = [&](double t, std::span<const double> y) {
    error.add(t, y, damped_oscillator(w, zeta, y0[0], y0[1], t));
  };
  ctol::integrate_ode(2, f, 0.0, y0, times, {}, observer, options);
  require_matched(error, static_cast<int>(times.size()));
}

TEST_CASE("ode: method options are checked and named", "[ode]") {
  auto f = [](double, std::span<const double> y, std::span<double> dydt) { dydt[0] = -y[0]; };
  const std::vector<double> y0{1.0};
  const std::vector<double> times{0.0, 1.0};
  auto with = [&](auto change) {
    OdeOptions options;
    change(options);
    return ctol::integrate_ode(1, f, 0.0, y0, times, {}, {}, options);
  };
  using ctol::InputError;
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.max_order = 13; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.max_order = -1; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) {
                    o.method = OdeMethod::bdf;
                    o.max_order = 6;
                  }),
                  InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.linear_solver_setup_frequency = -1; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.jacobian_evaluation_frequency = -1; }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) { o.method = static_cast<OdeMethod>(99); }), InputError);
  CHECK_THROWS_AS(with([](OdeOptions& o) {
                    o.method = OdeMethod::arkode_erk;
                    o.erk_table = static_cast<ctol::ErkTable>(99);
                  }),
                  InputError);

  OdeOptions options;
  CHECK(ctol::describe(options) == "cvode-adams");
  options.max_order = 6;
  options.linear_solver_setup_frequency = 50;
  CHECK(ctol::describe(options) == "cvode-adams-maxord6-lsetup50");
  options.method = OdeMethod::arkode_erk;
  options.erk_table = ctol::ErkTable::fehlberg_13_7_8;
  CHECK(ctol::describe(options) == "arkode-fehlberg-13-7-8");
  options.method = OdeMethod::dop853;
  CHECK(ctol::describe(options) == "dop853");
}

TEST_CASE("ode: a step whose stages leave the domain of f is retried shorter", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::dop853, OdeMethod::verner7);
  INFO(method_name(method));
  // y' = cos t, y = sin t; f is defined only within 1e-6 of the solution, which the accepted
  // steps keep to at rtol 1e-7 while the stages of the longer steps that the error control
  // tries do not.
  int outside = 0;
  auto f = [&](double t, std::span<const double> y, std::span<double> dydt) {
    if (std::abs(y[0] - std::sin(t)) > 1e-6) {
      ++outside;
      throw ctol::SimulationError("outside the domain of f",
                                  ctol::SimulationFailure::transform_infeasible, t);
    }
    dydt[0] = std::cos(t);
  };
  OdeOptions options;
  options.method = method;
  options.relative_tolerance = 1e-7;
  options.absolute_tolerance = 1e-7;
  WeightedError error;
  error.rtol = error.atol = 1e-6;
  auto observer = [&](double t, std::span<const double> y) {
    const std::array<double, 1> exact{std::sin(t)};
    error.add(t, y, exact);
  };
  const std::vector<double> y0{0.0};
  const auto stats =
      ctol::integrate_ode(1, f, 0.0, y0, output_grid(0.0, 0.1, 200), {}, observer, options);
  CHECK(outside > 0);
  CHECK(stats.domain_rejections == outside);
  require_matched(error, 201);
}

TEST_CASE("ode: a solution that reaches the edge of the domain of f fails there", "[ode]") {
  const OdeMethod method = GENERATE(OdeMethod::dop853, OdeMethod::verner7);
  const auto kind =
      GENERATE(ctol::SimulationFailure::transform_infeasible, ctol::SimulationFailure::diverged);
  INFO(method_name(method) << ", " << ctol::to_string(kind));
  // y' = 1, y = t, and f is undefined from y = 1 on: the solution reaches the edge at t = 1.
  int outside = 0;
  auto f = [&](double t, std::span<const double> y, std::span<double> dydt) {
    if (y[0] >= 1.0) {
      ++outside;
      throw ctol::SimulationError("outside the domain of f", kind, t);
    }
    dydt[0] = 1.0;
  };
  OdeOptions options;
  options.method = method;
  const std::vector<double> y0{0.0};
  try {
    ctol::integrate_ode(1, f, 0.0, y0, output_grid(0.0, 0.1, 20), {}, {}, options);
    FAIL("no exception");
  } catch (const ctol::SimulationError& e) {
    CHECK(e.kind() == kind);
    REQUIRE(e.time_s().has_value());
    CHECK(*e.time_s() >= 1.0 - 1e-12);
    if (kind == ctol::SimulationFailure::transform_infeasible) {
      CHECK(outside == 10);  // the retries, the last of which stands
      CHECK(*e.time_s() <= 1.0 + 1e-5);
    } else {
      CHECK(outside == 1);  // any other failure comes out at once
    }
  }
}
