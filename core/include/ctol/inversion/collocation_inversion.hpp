// A second, independent stable inversion: Newton's method on a collocation discretisation of the
// two-point boundary-value problem for the bounded solution of theta'' = F(theta, theta', t).
// Shares only the contract (grid, horizon, BoundedSolution) with the Picard iteration, so that
// agreement between the two is evidence for both.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "ctol/inversion/stable_inversion.hpp"

namespace ctol {

struct CollocationOptions {
  double step_s = 0.01;                 // grid step (make_inversion_grid)
  double tolerance_rad = 1e-12;         // stop when the Newton step's max |delta theta| is below it
  double truncation_tolerance = 1e-13;  // relative, sets the horizon (choose_horizon)
  int max_iterations = 20;
};

// On the horizon and grid invert_picard uses (choose_horizon, the breakpoints as knots), the
// boundary-value problem: y = (theta - trim_theta, theta') has no stable-mode component at the
// start and no unstable-mode component at the end (modes of the saddle, eigenvectors
// (1, lambda)). Compressed Hermite-Simpson collocation (4th order, midpoint states eliminated),
// each interval on its own so F is taken one-sided at interval ends that are knots; Newton from
// trim with a central-difference Jacobian of F, solved by banded LU with partial pivoting.
// method = "collocation"; history.back().residual_41 from inversion_residual. Throws
// InversionError with the update history when Newton does not converge in max_iterations, an
// update grows (the iterate has left Newton's basin) or F cannot be evaluated; InputError on
// bad options.
BoundedSolution invert_collocation(const SaddleDynamics& dynamics,
                                   const CollocationOptions& options = {});

// Which method supplies the bounded solution of a feedforward: the paper's Picard iteration
// (the default everywhere), Newton collocation, or Picard and, where it fails, collocation.
enum class InversionMethod { picard, collocation, picard_then_collocation };
const char* to_string(InversionMethod method);
// "picard", "collocation", "picard_then_collocation"; InputError naming them for anything else.
InversionMethod inversion_method_from_string(std::string_view name);
std::vector<std::string> inversion_method_names();

// The bounded solution by `method`: invert_picard with `options`; invert_collocation on the same
// grid (options.step_s and truncation_tolerance, the collocation defaults otherwise); or Picard
// and, when it throws InversionError, collocation (whose error, if it fails too, carries both
// messages, the collocation's reason and updates).
BoundedSolution invert_bounded(const SaddleDynamics& dynamics, InversionMethod method,
                               const InversionOptions& options = {});

}  // namespace ctol
