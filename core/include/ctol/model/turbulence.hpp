// Atmospheric turbulence at low altitude: the Dryden model of the flying-qualities specification
// MIL-F-8785C (section 3.7.2) and MIL-HDBK-1797 (appendix A, 4.9.1 and 4.9.2), longitudinal and
// vertical gust velocities u_g and w_g, and deterministic realisations of them from a seed.
//
// Low altitude (h from 10 to 1000 ft above ground, h in ft):
//   sigma_w = 0.1 W20,  sigma_u = sigma_w / (0.177 + 0.000823 h)^0.4,
//   L_w = h,            L_u = h / (0.177 + 0.000823 h)^1.2,
// W20 the wind at 20 ft: 15, 30, 45 kt for light, moderate, severe turbulence. Frozen turbulence
// (Taylor): a spatial frequency Omega is the temporal frequency omega = Omega V at airspeed V. The
// one-sided spectra of MIL-F-8785C in omega (each integrates to sigma^2 over [0, inf)):
//   Phi_u(omega) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u omega / V)^2)
//   Phi_w(omega) = sigma_w^2 (L_w / (pi V)) (1 + 3 (L_w omega / V)^2) / (1 + (L_w omega / V)^2)^2
// and their autocorrelations R_u(tau) = sigma_u^2 exp(-V tau / L_u),
// R_w(tau) = sigma_w^2 (1 - V tau / (2 L_w)) exp(-V tau / L_w).
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/results/results_io.hpp"

namespace ctol {

enum class TurbulenceIntensity { none, light, moderate, severe };
TurbulenceIntensity turbulence_intensity_from_string(std::string_view name);  // InputError
const char* to_string(TurbulenceIntensity intensity);
// W20 of the specification, m/s: 0, 15, 30, 45 kt.
double wind_at_20_ft_mps(TurbulenceIntensity intensity);

// The heights above ground the low-altitude formulas hold for: 10 to 1000 ft.
inline constexpr double kMinTurbulenceHeightM = 3.048;
inline constexpr double kMaxTurbulenceHeightM = 304.8;

struct DrydenParameters {
  double sigma_u_mps = 0.0;
  double sigma_w_mps = 0.0;
  double length_u_m = 0.0;
  double length_w_m = 0.0;
};
// The low-altitude intensities and scale lengths (SI) at `height_m` above ground; InputError
// outside [kMinTurbulenceHeightM, kMaxTurbulenceHeightM].
DrydenParameters dryden_low_altitude(TurbulenceIntensity intensity, double height_m);

// The one-sided spectra (m/s)^2 per rad/s at omega (rad/s), the fraction of the variance below
// omega (their integral from 0, over sigma^2), and the autocorrelations at lag tau (s), for
// airspeed V (m/s).
double dryden_spectrum_u(const DrydenParameters& p, double airspeed_mps, double omega);
double dryden_spectrum_w(const DrydenParameters& p, double airspeed_mps, double omega);
double dryden_variance_fraction_u(const DrydenParameters& p, double airspeed_mps, double omega);
double dryden_variance_fraction_w(const DrydenParameters& p, double airspeed_mps, double omega);
double dryden_autocorrelation_u(const DrydenParameters& p, double airspeed_mps, double tau);
double dryden_autocorrelation_w(const DrydenParameters& p, double airspeed_mps, double tau);

// What a run flies in: an intensity, the seed of its realisation and the height above ground
// (constant: the manoeuvre follows the terrain).
struct Disturbance {
  TurbulenceIntensity intensity = TurbulenceIntensity::none;
  std::uint64_t seed = 1;
  double height_above_ground_m = 30.0;
};
nlohmann::json to_json(const Disturbance& disturbance);

// How a realisation is built: `components` sinusoids per gust velocity, in bins log-spaced
// between lowest_fraction V / L_u (a period far beyond any run) and max_frequency_radps; the
// lowest bin reaches down to 0. Above max_frequency_radps the spectrum is left out: at 130 m/s
// 60 rad/s is a wavelength 2 pi V / omega of 13.6 m, two chords of the DC-8; shorter gusts do
// not act uniformly on the wing, which a point-mass model of the forces cannot represent.
// tabulated_s > 0: over [0, tabulated_s] the sums are evaluated through piecewise Chebyshev
// interpolants of degree 31 on pieces of 15 / max_frequency_radps s (each component at most
// 7.5 rad across a piece), which agree with them to rounding (about 1e-14 of the intensity) and
// cost a few dozen multiplications instead of a cosine per component.
struct GustFieldOptions {
  int components = 96;
  double lowest_fraction = 0.01;
  double max_frequency_radps = 60.0;
  double tabulated_s = 0.0;
};

// The wind at the aircraft, m/s: u along +X (the direction of flight; a tailwind is positive),
// w along +Z (up). The air-relative velocity is the inertial one minus this.
struct GustVelocity {
  double u_mps = 0.0;
  double w_mps = 0.0;
};

// The wind a plant flies in, as a function of time: Dryden turbulence (GustField below) or a
// signal given by its values (wind_signal.hpp). Read from several threads at once.
class WindField {
 public:
  virtual ~WindField() = default;
  virtual GustVelocity at(double t) const = 0;
};

// A realisation: u_g(t) = sum_k a_k cos(omega_k t + phi_k), likewise w_g, with independent
// draws. Each component stands for one bin of the spectrum: a_k^2 / 2 is the bin's variance
// (the exact integral of Phi over it), omega_k is drawn from Phi restricted to the bin (so the
// expected autocorrelation is exactly the integral of Phi cos(omega tau) over the bins) and phi_k
// is uniform. A sum of sinusoids is infinitely differentiable in t, so a variable-step integrator
// of any order sees a smooth forcing, and costs no state; random frequencies never repeat.
// Draws from SplitMix64 seeded by the seed alone: the same seed gives the same gusts everywhere.
class GustField : public WindField {
 public:
  struct Component {
    double amplitude_mps = 0.0;
    double frequency_radps = 0.0;
    double phase_rad = 0.0;
  };
  // InputError for intensity none, a height outside the formulas' range, a speed or options
  // out of range.
  GustField(const Disturbance& disturbance, double airspeed_mps, GustFieldOptions options = {});

  GustVelocity at(double t) const override;
  // The sums themselves, whatever the options.
  GustVelocity sum_at(double t) const;

  const Disturbance& disturbance() const { return disturbance_; }
  const DrydenParameters& parameters() const { return parameters_; }
  double airspeed_mps() const { return airspeed_mps_; }
  const GustFieldOptions& options() const { return options_; }
  // The bin edges (rad/s; the first bin reaches down to 0) and the components of u_g and w_g.
  const std::vector<double>& bin_edges_u() const { return edges_u_; }
  const std::vector<double>& bin_edges_w() const { return edges_w_; }
  const std::vector<Component>& components_u() const { return u_; }
  const std::vector<Component>& components_w() const { return w_; }

 private:
  Disturbance disturbance_;
  DrydenParameters parameters_;
  double airspeed_mps_;
  GustFieldOptions options_;
  std::vector<double> edges_u_, edges_w_;
  std::vector<Component> u_, w_;
  void tabulate();

  double piece_s_ = 0.0;
  std::size_t pieces_ = 0;
  std::vector<double> chebyshev_u_, chebyshev_w_;  // 32 coefficients per piece
};

// The gusts at the given times: columns t_s, u_g_mps, w_g_mps (gusts.csv beside a trajectory).
CsvTable gust_table(const WindField& gusts, const std::vector<double>& times_s);

}  // namespace ctol
