// Private to the inversion layer: the Picard iteration of invert_picard on a grid the caller
// chooses, with the stable mode's value at the grid's start given. invert_picard is this on the
// whole-line horizon with 0 there; a preview window (preview_inversion.hpp) is this on
// [t, t + Tp] with the stable mode carried over from the window before.
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

// The bounded solution of theta'' = F on `grid` with w_s(start) = stable_start and
// w_u(end) = 0, where theta - trim = w_s + w_u and theta' = ls w_s + lu w_u (the saddle's modes).
// Errors as invert_picard. `window` is what a caller that solves many nearby problems (a
// preview's windows) gives the iteration.
class SharedGridPoints;
struct PicardWindow {
  FirstIterate first_iterate;  // the first iterate; empty: trim
  // theta'' only on the first this many nodes, the result's arrays that long, when that is fewer
  // than the grid's: a caller that keeps only the start of the result pays F there alone.
  std::size_t second_derivative_nodes = std::numeric_limits<std::size_t>::max();
  // F prepared at these nodes: the grid is the slice of shared->grid() from node `offset`
  // (SharedGridPoints::match).
  SharedGridPoints* shared = nullptr;
  std::size_t offset = 0;
};
BoundedSolution picard_on_grid(const SaddleDynamics& dynamics, InversionGrid grid,
                               double stable_start, const InversionOptions& options,
                               const PicardWindow& window = {});

// inversion_residual with F at each node taken from solution.theta_ddot_right, which must hold
// F of this iterate (GridSecondDerivatives::evaluate): the Picard loop has them already, and
// the residual costs no evaluation of its own.
double inversion_residual_from_right_values(const SaddleDynamics& dynamics,
                                            const BoundedSolution& solution);

// F prepared once at the nodes of a grid that many windows are slices of (a preview's): every
// node from the right, every interior knot from the left too (SaddleDynamics::at_points), so
// that what depends on t alone is computed once per node, not once per window that holds it.
// Refers to the dynamics; one thread uses it at a time.
class SharedGridPoints {
 public:
  SharedGridPoints(const SaddleDynamics& dynamics, InversionGrid grid);
  const InversionGrid& grid() const { return grid_; }
  // The index of the node of the grid where a slice starts that is `window` node for node (to
  // within 1e-9 of its step, with the same interior knots); `window`'s nodes are then set to the
  // slice's. None where no slice is.
  std::optional<std::size_t> match(InversionGrid& window) const;

 private:
  friend class GridSecondDerivatives;
  InversionGrid grid_;
  std::vector<std::size_t> knots_;  // the interior knots of grid_
  std::unique_ptr<SaddleDynamics::PointEvaluation> right_, left_of_knots_;
};

// F on both sides of every node of a grid (they differ only at the interior knots), or of its
// first `nodes` nodes, for one iterate after another: the points are prepared once
// (SaddleDynamics::at_points), or were for a grid it is a slice of. Refers to the dynamics, or
// to `shared`.
class GridSecondDerivatives {
 public:
  GridSecondDerivatives(const SaddleDynamics& dynamics, const InversionGrid& grid,
                        std::size_t nodes = std::numeric_limits<std::size_t>::max());
  // `grid` is the slice of shared.grid() from node `offset` (SharedGridPoints::match).
  GridSecondDerivatives(SharedGridPoints& shared, std::size_t offset, const InversionGrid& grid,
                        std::size_t nodes = std::numeric_limits<std::size_t>::max());
  // theta_ddot_right/left of `s` from F at its theta, theta_dot (one entry per node; past the
  // nodes prepared, theta_ddot_right keeps what it held).
  void fill(BoundedSolution& s);
  // Only theta_ddot_right of `s`, and the left limits at the interior knots (left_at_knots).
  void evaluate(BoundedSolution& s);
  // F from the left at knot_index[1], ..., knot_index[size - 2], from the last evaluate or fill.
  const std::vector<double>& left_at_knots() const { return knot_values_; }

 private:
  void set_knots(const InversionGrid& grid);
  // Prepared here, or the shared ones (then empty).
  std::unique_ptr<SaddleDynamics::PointEvaluation> own_nodes_, own_left_of_knots_;
  SaddleDynamics::PointEvaluation* nodes_ = nullptr;          // every node, from the right
  SaddleDynamics::PointEvaluation* left_of_knots_ = nullptr;  // the interior knots
  std::size_t count_ = 0;                                     // the nodes evaluated
  std::size_t node_offset_ = 0, knot_offset_ = 0;             // of this grid's first in them
  std::vector<std::size_t> knots_;                            // interior, up to count_
  std::vector<double> knot_theta_, knot_theta_dot_, knot_values_;
};

}  // namespace ctol
