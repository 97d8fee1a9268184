// Private to the inversion layer: the Picard iteration of invert_picard on a grid the caller
// chooses, with the stable mode's value at the grid's start given. invert_picard is this on the
// whole-line horizon with 0 there; a preview window (preview_inversion.hpp) is this on
// [t, t + Tp] with the stable mode carried over from the window before.
#pragma once

#include <memory>
#include <vector>

#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

// The bounded solution of theta'' = F on `grid` with w_s(start) = stable_start and
// w_u(end) = 0, where theta - trim = w_s + w_u and theta' = ls w_s + lu w_u (the saddle's modes).
// Errors as invert_picard.
BoundedSolution picard_on_grid(const SaddleDynamics& dynamics, InversionGrid grid,
                               double stable_start, const InversionOptions& options);

// inversion_residual with F at each node taken from solution.theta_ddot_right, which must hold
// F of this iterate (GridSecondDerivatives::evaluate): the Picard loop has them already, and
// the residual costs no evaluation of its own.
double inversion_residual_from_right_values(const SaddleDynamics& dynamics,
                                            const BoundedSolution& solution);

// F on both sides of every node of a grid (they differ only at the interior knots), for one
// iterate after another: the points are prepared once (SaddleDynamics::at_points). Refers to
// the dynamics.
class GridSecondDerivatives {
 public:
  GridSecondDerivatives(const SaddleDynamics& dynamics, const InversionGrid& grid);
  // theta_ddot_right/left of `s` from F at its theta, theta_dot (one entry per node).
  void fill(BoundedSolution& s);
  // Only theta_ddot_right of `s`, and the left limits at the interior knots (left_at_knots).
  void evaluate(BoundedSolution& s);
  // F from the left at knot_index[1], ..., knot_index[size - 2], from the last evaluate or fill.
  const std::vector<double>& left_at_knots() const { return knot_values_; }

 private:
  std::unique_ptr<SaddleDynamics::PointEvaluation> nodes_;          // every node, from the right
  std::unique_ptr<SaddleDynamics::PointEvaluation> left_of_knots_;  // the interior knots
  std::vector<std::size_t> knots_;
  std::vector<double> knot_theta_, knot_theta_dot_, knot_values_;
};

}  // namespace ctol
