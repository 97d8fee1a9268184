#include "ctol/model/turbulence.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/enum_names.hpp"
#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

constexpr double kFoot = 0.3048;
constexpr double kKnot = 1852.0 / 3600.0;
constexpr double kPi = std::numbers::pi;

// SplitMix64 (Steele, Lea, Flood 2014): the same numbers on every platform and library.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  double uniform() {  // in (0, 1)
    return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
  }

 private:
  std::uint64_t state_;
};

// The variance fractions as functions of x = L omega / V (the spectra's closed-form integrals).
double fraction_u(double x) {
  return 2.0 / kPi * std::atan(x);
}
double fraction_w(double x) {
  return (2.0 * std::atan(x) - x / (1.0 + x * x)) / kPi;
}

// x in [low, high] with fraction(x) = target, by bisection: the fractions are increasing.
template <class Fraction>
double inverse_fraction(Fraction fraction, double target, double low, double high) {
  for (int i = 0; i < 200 && high - low > 1e-15 * high; ++i) {
    const double middle = 0.5 * (low + high);
    (fraction(middle) < target ? low : high) = middle;
  }
  return 0.5 * (low + high);
}

// One gust velocity: the bins between `edges`, each a component drawn from the spectrum on it.
template <class Fraction>
std::vector<GustField::Component> components_of(Fraction fraction, double sigma, double length,
                                                double airspeed, const std::vector<double>& edges,
                                                SplitMix64& random) {
  std::vector<GustField::Component> components;
  const double scale = length / airspeed;  // x = scale omega
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) {
    const double low = k == 0 ? 0.0 : scale * edges[k];
    const double high = scale * edges[k + 1];
    const double f_low = fraction(low), f_high = fraction(high);
    const double x =
        inverse_fraction(fraction, f_low + random.uniform() * (f_high - f_low), low, high);
    GustField::Component c;
    c.amplitude_mps = sigma * std::sqrt(2.0 * (f_high - f_low));
    c.frequency_radps = x / scale;
    c.phase_rad = 2.0 * kPi * random.uniform();
    components.push_back(c);
  }
  return components;
}

std::vector<double> log_spaced(double low, double high, int bins) {
  std::vector<double> edges(static_cast<std::size_t>(bins) + 1);
  for (int i = 0; i <= bins; ++i) {
    edges[static_cast<std::size_t>(i)] = low * std::pow(high / low, static_cast<double>(i) / bins);
  }
  edges.back() = high;
  return edges;
}

double sum_of(const std::vector<GustField::Component>& components, double t) {
  double sum = 0.0;
  for (const GustField::Component& c : components) {
    sum += c.amplitude_mps * std::cos(c.frequency_radps * t + c.phase_rad);
  }
  return sum;
}

constexpr std::size_t kChebyshevPoints = 32;

// The coefficients of the degree-31 interpolant of f at the Chebyshev points of [a, b].
template <class F>
void chebyshev_coefficients(F f, double a, double b, double* coefficients) {
  std::array<double, kChebyshevPoints> values{};
  const double n = static_cast<double>(kChebyshevPoints);
  for (std::size_t k = 0; k < kChebyshevPoints; ++k) {
    const double theta = kPi * (static_cast<double>(k) + 0.5) / n;
    values[k] = f(a + 0.5 * (b - a) * (std::cos(theta) + 1.0));
  }
  for (std::size_t j = 0; j < kChebyshevPoints; ++j) {
    double sum = 0.0;
    for (std::size_t k = 0; k < kChebyshevPoints; ++k) {
      sum +=
          values[k] * std::cos(kPi * static_cast<double>(j) * (static_cast<double>(k) + 0.5) / n);
    }
    coefficients[j] = (j == 0 ? 1.0 : 2.0) * sum / n;
  }
}

// Clenshaw's sum of c_j T_j(x).
double chebyshev_value(const double* c, double x) {
  double b1 = 0.0, b2 = 0.0;
  for (std::size_t j = kChebyshevPoints - 1; j > 0; --j) {
    const double b0 = 2.0 * x * b1 - b2 + c[j];
    b2 = b1;
    b1 = b0;
  }
  return x * b1 - b2 + c[0];
}

constexpr EnumNames<TurbulenceIntensity, 4> kIntensityNames{{
    {TurbulenceIntensity::none, "none"},
    {TurbulenceIntensity::light, "light"},
    {TurbulenceIntensity::moderate, "moderate"},
    {TurbulenceIntensity::severe, "severe"},
}};

}  // namespace

TurbulenceIntensity turbulence_intensity_from_string(std::string_view name) {
  return enum_from_name(kIntensityNames, name, "turbulence intensity");
}

const char* to_string(TurbulenceIntensity intensity) {
  return enum_name(kIntensityNames, intensity);
}

double wind_at_20_ft_mps(TurbulenceIntensity intensity) {
  switch (intensity) {
    case TurbulenceIntensity::none:
      return 0.0;
    case TurbulenceIntensity::light:
      return 15.0 * kKnot;
    case TurbulenceIntensity::moderate:
      return 30.0 * kKnot;
    case TurbulenceIntensity::severe:
      break;
  }
  return 45.0 * kKnot;
}

DrydenParameters dryden_low_altitude(TurbulenceIntensity intensity, double height_m) {
  if (!(height_m >= kMinTurbulenceHeightM) || !(height_m <= kMaxTurbulenceHeightM)) {
    throw InputError(fmt::format(
        "turbulence: height above ground {} m is outside the low-altitude model's 3.048-304.8 m "
        "(10-1000 ft)",
        height_m));
  }
  const double h_ft = height_m / kFoot;
  const double denominator = 0.177 + 0.000823 * h_ft;
  DrydenParameters p;
  p.sigma_w_mps = 0.1 * wind_at_20_ft_mps(intensity);
  p.sigma_u_mps = p.sigma_w_mps / std::pow(denominator, 0.4);
  p.length_w_m = height_m;
  p.length_u_m = h_ft / std::pow(denominator, 1.2) * kFoot;
  return p;
}

double dryden_spectrum_u(const DrydenParameters& p, double v, double omega) {
  const double x = p.length_u_m * omega / v;
  return p.sigma_u_mps * p.sigma_u_mps * 2.0 * p.length_u_m / (kPi * v) / (1.0 + x * x);
}

double dryden_spectrum_w(const DrydenParameters& p, double v, double omega) {
  const double x = p.length_w_m * omega / v;
  const double q = 1.0 + x * x;
  return p.sigma_w_mps * p.sigma_w_mps * p.length_w_m / (kPi * v) * (1.0 + 3.0 * x * x) / (q * q);
}

double dryden_variance_fraction_u(const DrydenParameters& p, double v, double omega) {
  return fraction_u(p.length_u_m * omega / v);
}

double dryden_variance_fraction_w(const DrydenParameters& p, double v, double omega) {
  return fraction_w(p.length_w_m * omega / v);
}

double dryden_autocorrelation_u(const DrydenParameters& p, double v, double tau) {
  return p.sigma_u_mps * p.sigma_u_mps * std::exp(-v * std::abs(tau) / p.length_u_m);
}

double dryden_autocorrelation_w(const DrydenParameters& p, double v, double tau) {
  const double s = v * std::abs(tau) / p.length_w_m;
  return p.sigma_w_mps * p.sigma_w_mps * (1.0 - 0.5 * s) * std::exp(-s);
}

nlohmann::json to_json(const Disturbance& d) {
  return {{"intensity", to_string(d.intensity)},
          {"seed", d.seed},
          {"height_above_ground_m", d.height_above_ground_m}};
}

GustField::GustField(const Disturbance& disturbance, double airspeed_mps, GustFieldOptions options)
    : disturbance_(disturbance), airspeed_mps_(airspeed_mps), options_(options) {
  if (disturbance.intensity == TurbulenceIntensity::none) {
    throw InputError("turbulence: a gust field needs an intensity other than none");
  }
  if (!(airspeed_mps > 0.0) || !std::isfinite(airspeed_mps)) {
    throw InputError(fmt::format("turbulence: airspeed {} m/s must be positive", airspeed_mps));
  }
  parameters_ = dryden_low_altitude(disturbance.intensity, disturbance.height_above_ground_m);
  const double lowest = options.lowest_fraction * airspeed_mps / parameters_.length_u_m;
  if (options.components < 1 || options.components > 100000 || !(lowest > 0.0) ||
      !(options.max_frequency_radps > lowest) || !std::isfinite(options.max_frequency_radps)) {
    throw InputError(fmt::format(
        "turbulence: {} components from {} to {} rad/s: need 1-100000 components and a band "
        "of positive frequencies",
        options.components, lowest, options.max_frequency_radps));
  }
  // The same bins for both; separate streams of one seed for u and w (independent processes).
  edges_u_ = log_spaced(lowest, options.max_frequency_radps, options.components);
  edges_w_ = edges_u_;
  SplitMix64 random_u(disturbance.seed * 2 + 0), random_w(disturbance.seed * 2 + 1);
  const DrydenParameters& p = parameters_;
  u_ = components_of(fraction_u, p.sigma_u_mps, p.length_u_m, airspeed_mps, edges_u_, random_u);
  w_ = components_of(fraction_w, p.sigma_w_mps, p.length_w_m, airspeed_mps, edges_w_, random_w);
  tabulate();
}

void GustField::tabulate() {
  if (!(options_.tabulated_s > 0.0)) return;
  if (!(options_.tabulated_s <= 1e5)) {
    throw InputError(
        fmt::format("turbulence: tabulated span {} s is beyond 1e5 s", options_.tabulated_s));
  }
  piece_s_ = 15.0 / options_.max_frequency_radps;
  pieces_ = static_cast<std::size_t>(std::ceil(options_.tabulated_s / piece_s_));
  chebyshev_u_.resize(pieces_ * kChebyshevPoints);
  chebyshev_w_.resize(pieces_ * kChebyshevPoints);
  for (std::size_t i = 0; i < pieces_; ++i) {
    const double a = static_cast<double>(i) * piece_s_, b = a + piece_s_;
    chebyshev_coefficients([&](double t) { return sum_of(u_, t); }, a, b,
                           &chebyshev_u_[i * kChebyshevPoints]);
    chebyshev_coefficients([&](double t) { return sum_of(w_, t); }, a, b,
                           &chebyshev_w_[i * kChebyshevPoints]);
  }
}

GustVelocity GustField::at(double t) const {
  if (pieces_ > 0 && t >= 0.0) {
    const auto i = static_cast<std::size_t>(t / piece_s_);
    if (i < pieces_) {
      const double x = 2.0 * (t - static_cast<double>(i) * piece_s_) / piece_s_ - 1.0;
      return {chebyshev_value(&chebyshev_u_[i * kChebyshevPoints], x),
              chebyshev_value(&chebyshev_w_[i * kChebyshevPoints], x)};
    }
  }
  return sum_at(t);
}

GustVelocity GustField::sum_at(double t) const {
  return {sum_of(u_, t), sum_of(w_, t)};
}

CsvTable gust_table(const WindField& gusts, const std::vector<double>& times_s) {
  CsvTable table({"t_s", "u_g_mps", "w_g_mps"});
  for (const double t : times_s) {
    const GustVelocity g = gusts.at(t);
    table.add_row({t, g.u_mps, g.w_mps});
  }
  return table;
}

}  // namespace ctol
