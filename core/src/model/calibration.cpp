#include "ctol/model/calibration.hpp"

#include <cmath>

#include <fmt/format.h>
#include <Eigen/LU>

#include "ctol/foundation/errors.hpp"
#include "ctol/model/normal_form.hpp"

namespace ctol {

CalibrationResult calibrate(const AircraftData& base, const CalibrationTargets& t) {
  AircraftData a = base;
  const double rho = a.air_density_kgpm3.value;
  const double S = a.wing_area_m2.value;
  const double m = a.mass_kg.value;
  const double cbar = a.mean_chord_m.value;
  // eps = eps0 I_y/(m g) and eps0 = CL_de / (cbar (Cm_de - cbar CL_de Cm_ad rho S / 4m)),
  // solved for CL_de.
  const double eps0 = t.eps * m * a.gravity_mps2.value / a.pitch_inertia_kgm2.value;
  a.CL_delta_e.value = eps0 * cbar * a.Cm_delta_e.value /
                       (1.0 + eps0 * cbar * cbar * a.Cm_alphadot.value * rho * S / (4.0 * m));

  auto residual = [&](const AircraftData& trial) {
    const NominalSystem n = nominal_system(scale(trial), t.airspeed_mps);
    return Eigen::Vector2d(n.trim.theta - t.trim_theta_rad,
                           n.A(3, 2) - t.zero_dynamics_coefficient);
  };
  auto with = [&](double Cm_alpha, double CL0) {
    AircraftData trial = a;
    trial.Cm_alpha.value = Cm_alpha;
    trial.CL0.value = CL0;
    return trial;
  };
  Eigen::Vector2d p(a.Cm_alpha.value, a.CL0.value);
  CalibrationResult result;
  for (int iteration = 1; iteration <= 50; ++iteration) {
    const Eigen::Vector2d r = residual(with(p[0], p[1]));
    if (std::abs(r[0]) < 1e-14 && std::abs(r[1]) < 1e-11) {
      result.newton_iterations = iteration - 1;
      break;
    }
    Eigen::Matrix2d J;
    for (int j = 0; j < 2; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(p[j]));
      Eigen::Vector2d plus = p, minus = p;
      plus[j] += h;
      minus[j] -= h;
      J.col(j) = (residual(with(plus[0], plus[1])) - residual(with(minus[0], minus[1]))) / (2 * h);
    }
    p -= J.partialPivLu().solve(r);
    if (iteration == 50) {
      throw DesignError(
          fmt::format("calibration: Newton did not converge (residual {}, {})", r[0], r[1]));
    }
  }
  result.aircraft = with(p[0], p[1]);
  const ScaledModel scaled = scale(result.aircraft);
  const NominalSystem n = nominal_system(scaled, t.airspeed_mps);
  result.trim_theta_rad = n.trim.theta;
  result.zero_dynamics_coefficient = n.A(3, 2);
  result.eps = scaled.eps;
  return result;
}

}  // namespace ctol
