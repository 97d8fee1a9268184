// A wind given by its values at control points, as a falsifier varies it: u_g and w_g at
// t_k = k T / N (k = 1 .. N) over a run of T seconds, zero at t = 0 and held after t_N, joined
// by the quintic smootherstep s(r) = 6 r^5 - 15 r^4 + 10 r^3. That join has zero first and
// second derivatives at every control point, so the signal is twice continuously
// differentiable (a variable-step integrator sees no kink) and never leaves the range of the
// two values it joins (no overshoot beyond the bounds the points are drawn in).
#pragma once

#include <vector>

#include "ctol/model/turbulence.hpp"

namespace ctol {

class ControlPointWind : public WindField {
 public:
  // InputError: no points, u and w of different lengths, a value that is not finite, a span
  // that is not positive and finite.
  ControlPointWind(std::vector<double> u_points_mps, std::vector<double> w_points_mps,
                   double span_s);

  GustVelocity at(double t) const override;

  const std::vector<double>& u_points_mps() const { return u_; }
  const std::vector<double>& w_points_mps() const { return w_; }
  double span_s() const { return span_s_; }

 private:
  std::vector<double> u_, w_;
  double span_s_;
};

}  // namespace ctol
