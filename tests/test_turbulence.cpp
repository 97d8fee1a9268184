// Dryden turbulence: the low-altitude formulas, the spectra, the construction of a realisation,
// and a long realisation's variance and autocorrelation (the spectrum's Fourier transform)
// against the formulas, within bounds computed from the construction's own statistics.
#include <cmath>
#include <numbers>
#include <vector>

#include <catch2/catch.hpp>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/plant.hpp"
#include "ctol/model/turbulence.hpp"

using namespace ctol;

namespace {

constexpr double kSpeed = 130.0;
constexpr double kFoot = 0.3048;
constexpr double kKnot = 1852.0 / 3600.0;

// Composite Simpson of f over [a, b] with n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n) {
  const double h = (b - a) / n;
  double sum = f(a) + f(b);
  for (int i = 1; i < n; ++i) sum += (i % 2 == 1 ? 4.0 : 2.0) * f(a + i * h);
  return sum * h / 3.0;
}

// Var of the time average over [0, T] of cos(Omega t + psi), psi uniform: (1 - cos OT)/(OT)^2.
double average_variance(double omega, double duration) {
  const double x = std::abs(omega * duration);
  return x < 1e-6 ? 0.5 : (1.0 - std::cos(x)) / (x * x);
}

// The spread of a time-averaged product of the realisation over the random phases, given its
// frequencies (a bound for every lag, exact at lag 0): sum_i p_i^2 g(2 w_i) + sum_{i<j} 4 p_i
// p_j (g(w_i - w_j) + g(w_i + w_j)), p the components' variances a^2 / 2.
double phase_spread(const std::vector<GustField::Component>& c, double duration) {
  double variance = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double pi = 0.5 * c[i].amplitude_mps * c[i].amplitude_mps;
    variance += pi * pi * average_variance(2.0 * c[i].frequency_radps, duration);
    for (std::size_t j = i + 1; j < c.size(); ++j) {
      const double pj = 0.5 * c[j].amplitude_mps * c[j].amplitude_mps;
      variance += 4.0 * pi * pj *
                  (average_variance(c[i].frequency_radps - c[j].frequency_radps, duration) +
                   average_variance(c[i].frequency_radps + c[j].frequency_radps, duration));
    }
  }
  return std::sqrt(variance);
}

// The spread of sum_k p_k cos(w_k tau) over the frequencies, each drawn from the spectrum on its
// bin: Var_k = p_k int_bin Phi cos^2 - (int_bin Phi cos)^2.
template <class Spectrum>
double frequency_spread(Spectrum phi, const std::vector<double>& edges, double tau) {
  double variance = 0.0;
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
    const double a = k == 0 ? 0.0 : edges[k], b = edges[k + 1];
    const double p = simpson(phi, a, b, 64);
    const double mean = simpson([&](double w) { return phi(w) * std::cos(w * tau); }, a, b, 64);
    const double square =
        simpson([&](double w) { return phi(w) * std::pow(std::cos(w * tau), 2); }, a, b, 64);
    variance += std::max(0.0, p * square - mean * mean);
  }
  return std::sqrt(variance);
}

}  // namespace

TEST_CASE("Dryden low-altitude intensities and scale lengths are the specification's",
          "[turbulence]") {
  const double h_ft = 30.0 / kFoot;
  const DrydenParameters p = dryden_low_altitude(TurbulenceIntensity::moderate, 30.0);
  CHECK(p.sigma_w_mps == Approx(0.1 * 30.0 * kKnot).epsilon(1e-14));
  CHECK(p.sigma_u_mps ==
        Approx(0.1 * 30.0 * kKnot / std::pow(0.177 + 0.000823 * h_ft, 0.4)).epsilon(1e-14));
  CHECK(p.length_w_m == Approx(30.0).epsilon(1e-14));
  CHECK(p.length_u_m ==
        Approx(h_ft / std::pow(0.177 + 0.000823 * h_ft, 1.2) * kFoot).epsilon(1e-14));
  // At 1000 ft the denominators are 1: the low-altitude model meets the isotropic one there.
  const DrydenParameters top = dryden_low_altitude(TurbulenceIntensity::severe, 304.8);
  CHECK(top.sigma_u_mps == Approx(top.sigma_w_mps).epsilon(1e-12));
  CHECK(top.length_u_m == Approx(top.length_w_m).epsilon(1e-12));
  CHECK(dryden_low_altitude(TurbulenceIntensity::light, 30.0).sigma_w_mps ==
        Approx(p.sigma_w_mps / 2.0));
  CHECK_THROWS_AS(dryden_low_altitude(TurbulenceIntensity::light, 2.0), InputError);
  CHECK_THROWS_AS(dryden_low_altitude(TurbulenceIntensity::light, 400.0), InputError);
  CHECK_THROWS_AS(turbulence_intensity_from_string("strong"), InputError);
  CHECK(turbulence_intensity_from_string("severe") == TurbulenceIntensity::severe);
}

TEST_CASE("The Dryden spectra integrate to the variance fractions and transform to R(tau)",
          "[turbulence]") {
  const DrydenParameters p = dryden_low_altitude(TurbulenceIntensity::severe, 30.0);
  auto phi_u = [&](double w) { return dryden_spectrum_u(p, kSpeed, w); };
  auto phi_w = [&](double w) { return dryden_spectrum_w(p, kSpeed, w); };
  const double su2 = p.sigma_u_mps * p.sigma_u_mps, sw2 = p.sigma_w_mps * p.sigma_w_mps;
  for (const double omega : {0.1, 1.0, 10.0}) {
    CHECK(simpson(phi_u, 0.0, omega, 20000) / su2 ==
          Approx(dryden_variance_fraction_u(p, kSpeed, omega)).epsilon(1e-9));
    CHECK(simpson(phi_w, 0.0, omega, 20000) / sw2 ==
          Approx(dryden_variance_fraction_w(p, kSpeed, omega)).epsilon(1e-9));
  }
  // Wiener-Khinchin: R(tau) = int_0^inf Phi cos(omega tau); the part beyond W is at most the
  // variance beyond W.
  const double W = 3000.0;
  for (const double tau : {0.2, 1.0}) {
    const double ru =
        simpson([&](double w) { return phi_u(w) * std::cos(w * tau); }, 0.0, W, 1200000);
    const double rw =
        simpson([&](double w) { return phi_w(w) * std::cos(w * tau); }, 0.0, W, 1200000);
    CHECK(std::abs(ru - dryden_autocorrelation_u(p, kSpeed, tau)) <=
          su2 * (1.0 - dryden_variance_fraction_u(p, kSpeed, W)) + 1e-9);
    CHECK(std::abs(rw - dryden_autocorrelation_w(p, kSpeed, tau)) <=
          sw2 * (1.0 - dryden_variance_fraction_w(p, kSpeed, W)) + 1e-9);
  }
}

TEST_CASE("A gust field's components carry the spectrum bin by bin, from the seed alone",
          "[turbulence]") {
  const Disturbance d{TurbulenceIntensity::moderate, 7, 30.0};
  const GustField field(d, kSpeed);
  const DrydenParameters& p = field.parameters();
  const auto& edges = field.bin_edges_w();
  const auto& w = field.components_w();
  REQUIRE(w.size() + 1 == edges.size());
  double total = 0.0;
  for (std::size_t k = 0; k < w.size(); ++k) {
    const double low = k == 0 ? 0.0 : edges[k];
    const double bin = dryden_variance_fraction_w(p, kSpeed, edges[k + 1]) -
                       dryden_variance_fraction_w(p, kSpeed, low);
    CHECK(0.5 * w[k].amplitude_mps * w[k].amplitude_mps ==
          Approx(p.sigma_w_mps * p.sigma_w_mps * bin).epsilon(1e-12));
    CHECK(w[k].frequency_radps >= low);
    CHECK(w[k].frequency_radps <= edges[k + 1]);
    total += 0.5 * w[k].amplitude_mps * w[k].amplitude_mps;
  }
  CHECK(total == Approx(p.sigma_w_mps * p.sigma_w_mps *
                        dryden_variance_fraction_w(p, kSpeed, field.options().max_frequency_radps))
                     .epsilon(1e-12));
  const GustField again(d, kSpeed);
  CHECK(again.at(12.345).u_mps == field.at(12.345).u_mps);
  CHECK(again.at(12.345).w_mps == field.at(12.345).w_mps);
  const GustField other(Disturbance{TurbulenceIntensity::moderate, 8, 30.0}, kSpeed);
  CHECK(other.at(12.345).w_mps != field.at(12.345).w_mps);
  CHECK_THROWS_AS(GustField(Disturbance{TurbulenceIntensity::none, 1, 30.0}, kSpeed), InputError);
}

TEST_CASE("A long realisation has the Dryden variance and autocorrelation", "[turbulence]") {
  const GustField field(Disturbance{TurbulenceIntensity::severe, 3, 30.0}, kSpeed);
  const DrydenParameters& p = field.parameters();
  const double dt = 0.01, duration = 2000.0;
  const auto n = static_cast<std::size_t>(duration / dt);
  std::vector<double> u(n), w(n);
  for (std::size_t i = 0; i < n; ++i) {
    const GustVelocity g = field.at(static_cast<double>(i) * dt);
    u[i] = g.u_mps;
    w[i] = g.w_mps;
  }
  const double top = field.options().max_frequency_radps;
  struct Axis {
    const char* name;
    const std::vector<double>& series;
    const std::vector<GustField::Component>& components;
    const std::vector<double>& edges;
    double (*spectrum)(const DrydenParameters&, double, double);
    double (*correlation)(const DrydenParameters&, double, double);
  };
  for (const Axis& a : {Axis{"u", u, field.components_u(), field.bin_edges_u(), dryden_spectrum_u,
                             dryden_autocorrelation_u},
                        Axis{"w", w, field.components_w(), field.bin_edges_w(), dryden_spectrum_w,
                             dryden_autocorrelation_w}}) {
    auto phi = [&](double omega) { return a.spectrum(p, kSpeed, omega); };
    const double spread_phases = phase_spread(a.components, duration);
    for (const double tau : {0.0, 0.05, 0.2, 0.5, 1.0, 2.0, 5.0}) {
      const auto lag = static_cast<std::size_t>(std::llround(tau / dt));
      double sum = 0.0;
      for (std::size_t i = 0; i + lag < n; ++i) sum += a.series[i] * a.series[i + lag];
      const double measured = sum / static_cast<double>(n - lag);
      // The formula's R(tau) without the spectrum above the top frequency (left out by
      // construction), that part by quadrature to 1e4 rad/s, beyond it at most its variance.
      const double beyond = simpson(
          [&](double omega) { return phi(omega) * std::cos(omega * tau); }, top, 1e4, 400000);
      const double expected = a.correlation(p, kSpeed, tau) - beyond;
      const double remainder = simpson(phi, 1e4, 1e6, 200000) + phi(1e6) * 1e6;
      const double spread_frequencies = tau == 0.0 ? 0.0 : frequency_spread(phi, a.edges, tau);
      const double tolerance =
          4.0 * std::hypot(spread_phases, spread_frequencies) + remainder + 1e-6;
      INFO(a.name << " tau " << tau << " s: measured " << measured << ", formula " << expected
                  << ", tolerance " << tolerance);
      CHECK(std::abs(measured - expected) <= tolerance);
      // Near lag 0 the bound is a few per cent of the variance; further out the random
      // frequencies within each bin spread the autocorrelation of one realisation more.
      if (tau <= 0.2) CHECK(tolerance < 0.06 * a.correlation(p, kSpeed, 0.0));
      CHECK(tolerance < 0.35 * a.correlation(p, kSpeed, 0.0));
    }
  }
}

TEST_CASE("In gusts the forces see the air-relative velocity, the kinematics the inertial one",
          "[turbulence]") {
  const auto gusts =
      std::make_shared<const GustField>(Disturbance{TurbulenceIntensity::severe, 5, 30.0}, kSpeed);
  const Plant still(dc8_default());
  const Plant gusty(dc8_default(), {}, gusts);
  State s;
  s << 120.0, 130.0 / 9.80665, 4.0, 0.45, 0.06, 0.01;
  const Measurement inertial = measure(s);
  const double t = 3.7;
  const Measurement air = gusty.air_relative(t, inertial);
  const GustVelocity g = gusts->at(t);
  const double gravity = still.model().g;
  const FlightPath expected =
      flight_path_of(s[1] - g.u_mps / gravity, s[3] - g.w_mps / gravity, s[4]);
  CHECK(air.path.v == expected.v);
  CHECK(air.path.alpha == expected.alpha);
  CHECK(air.state == s);
  const Controls u{0.2, 0.01};
  const State d = gusty.derivative(air, u);
  CHECK(d[0] == s[1]);  // kinematics: inertial
  CHECK(d[2] == s[3]);
  CHECK(d[1] != still.derivative(inertial, u)[1]);  // forces: changed by the gust
  CHECK(still.gusts() == nullptr);
}

TEST_CASE("A tabulated gust field is its sum of sinusoids to rounding", "[turbulence]") {
  GustFieldOptions options;
  options.tabulated_s = 121.0;
  const GustField field(Disturbance{TurbulenceIntensity::severe, 9, 30.0}, kSpeed, options);
  const double sigma = field.parameters().sigma_u_mps;
  double worst = 0.0;
  for (int i = 0; i <= 130000; ++i) {
    const double t = 0.001 * i + 1e-4;  // past the span too, where the sums are used
    const GustVelocity a = field.at(t), b = field.sum_at(t);
    worst = std::max({worst, std::abs(a.u_mps - b.u_mps), std::abs(a.w_mps - b.w_mps)});
  }
  INFO("largest difference " << worst << " m/s");
  CHECK(worst < 1e-12 * sigma * 100.0);
  CHECK(field.at(125.0).u_mps == field.sum_at(125.0).u_mps);
}
