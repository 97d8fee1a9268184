#include "ctol/model/wind_signal.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {

namespace {

void check_points(const std::vector<double>& points, const char* name) {
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!std::isfinite(points[k])) {
      throw InputError(fmt::format("wind signal: {}[{}] is not finite", name, k));
    }
  }
}

double smootherstep(double r) {
  return r * r * r * (r * (6.0 * r - 15.0) + 10.0);
}

// The value at t of points held at t_k = k h (k = 1 .. N), starting from 0 at t = 0.
double joined(const std::vector<double>& points, double h, double t) {
  if (t <= 0.0) return 0.0;
  const double position = t / h;  // in [k, k + 1): between point k (0 at k = 0) and k + 1
  const auto k = static_cast<std::size_t>(position);
  if (k >= points.size()) return points.back();
  const double from = k == 0 ? 0.0 : points[k - 1];
  const double to = points[k];
  const double value = from + (to - from) * smootherstep(position - static_cast<double>(k));
  return std::clamp(value, std::min(from, to), std::max(from, to));  // rounding stays inside
}

}  // namespace

ControlPointWind::ControlPointWind(std::vector<double> u_points_mps,
                                   std::vector<double> w_points_mps, double span_s)
    : u_(std::move(u_points_mps)), w_(std::move(w_points_mps)), span_s_(span_s) {
  if (u_.empty() || u_.size() != w_.size()) {
    throw InputError(
        fmt::format("wind signal: {} u_g and {} w_g points (the same number, at "
                    "least one, of each)",
                    u_.size(), w_.size()));
  }
  if (!(std::isfinite(span_s_) && span_s_ > 0.0)) {
    throw InputError(fmt::format("wind signal: span {} s must be positive and finite", span_s_));
  }
  check_points(u_, "u_g");
  check_points(w_, "w_g");
}

GustVelocity ControlPointWind::at(double t) const {
  const double h = span_s_ / static_cast<double>(u_.size());
  return {joined(u_, h, t), joined(w_, h, t)};
}

}  // namespace ctol
