#include "ctol/inversion/collocation_inversion.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Core>

#include "ctol/foundation/enum_names.hpp"
#include "ctol/foundation/errors.hpp"
#include "inversion_history.hpp"

namespace ctol {
namespace {

// F and its partial derivatives at one point. Central differences: F is smooth in (theta,
// theta') (only t has breakpoints), and 1e-6 keeps truncation and rounding both near 1e-10.
struct Sample {
  double F = 0.0, F_theta = 0.0, F_omega = 0.0;
};

constexpr double kDifferenceStep = 1e-6;

Sample sample(const SaddleDynamics& F, double theta, double omega, double t, int side) {
  const double d = kDifferenceStep;
  return {F(theta, omega, t, side),
          (F(theta + d, omega, t, side) - F(theta - d, omega, t, side)) / (2.0 * d),
          (F(theta, omega + d, t, side) - F(theta, omega - d, t, side)) / (2.0 * d)};
}

// Jacobian of the first-order field f(y) = (theta', F) with respect to y = (theta, theta').
Eigen::Matrix2d field_jacobian(const Sample& s) {
  Eigen::Matrix2d J;
  J << 0.0, 1.0, s.F_theta, s.F_omega;
  return J;
}

// Gaussian elimination with partial pivoting on a band matrix (LAPACK's dgbtf2 and dgbtrs, band
// storage with room for the pivoting fill). The Newton matrix has two sub- and two
// superdiagonals; on it (26k unknowns at step 0.01) Eigen's SparseLU took 20-30 ms per
// factorisation, more than all of F's evaluations, against about 1 ms here.
class BandLU {
 public:
  BandLU(std::ptrdiff_t size, std::ptrdiff_t lower, std::ptrdiff_t upper)
      : n_(size),
        kl_(lower),
        kv_(lower + upper),
        ld_(2 * lower + upper + 1),
        ab_(static_cast<std::size_t>(ld_ * size), 0.0),
        pivot_(static_cast<std::size_t>(size)) {}

  void clear() { std::fill(ab_.begin(), ab_.end(), 0.0); }
  // Entry (r, c) with -upper <= r - c <= lower before factorisation (-(lower + upper) after).
  double& operator()(std::ptrdiff_t r, std::ptrdiff_t c) {
    return ab_[static_cast<std::size_t>(kv_ + r - c + c * ld_)];
  }

  // False if a pivot is exactly zero (singular matrix).
  bool factorize() {
    std::ptrdiff_t ju = 0;  // last column the row interchanges so far reach
    for (std::ptrdiff_t j = 0; j < n_; ++j) {
      const std::ptrdiff_t km = std::min(kl_, n_ - 1 - j);
      std::ptrdiff_t jp = 0;
      for (std::ptrdiff_t i = 1; i <= km; ++i) {
        if (std::abs((*this)(j + i, j)) > std::abs((*this)(j + jp, j))) jp = i;
      }
      pivot_[static_cast<std::size_t>(j)] = j + jp;
      if ((*this)(j + jp, j) == 0.0) return false;
      ju = std::max(ju, std::min(j + kv_ - kl_ + jp, n_ - 1));
      if (jp != 0) {
        for (std::ptrdiff_t c = j; c <= ju; ++c) std::swap((*this)(j, c), (*this)(j + jp, c));
      }
      const double inverse = 1.0 / (*this)(j, j);
      for (std::ptrdiff_t i = 1; i <= km; ++i) (*this)(j + i, j) *= inverse;
      for (std::ptrdiff_t c = j + 1; c <= ju; ++c) {
        const double u = (*this)(j, c);
        if (u == 0.0) continue;
        for (std::ptrdiff_t i = 1; i <= km; ++i) (*this)(j + i, c) -= (*this)(j + i, j) * u;
      }
    }
    return true;
  }

  // b := A^-1 b with the factors.
  void solve(std::vector<double>& b) {
    for (std::ptrdiff_t j = 0; j + 1 < n_; ++j) {
      const std::ptrdiff_t km = std::min(kl_, n_ - 1 - j);
      const std::ptrdiff_t l = pivot_[static_cast<std::size_t>(j)];
      if (l != j) std::swap(b[static_cast<std::size_t>(l)], b[static_cast<std::size_t>(j)]);
      for (std::ptrdiff_t i = 1; i <= km; ++i) {
        b[static_cast<std::size_t>(j + i)] -= (*this)(j + i, j) * b[static_cast<std::size_t>(j)];
      }
    }
    for (std::ptrdiff_t j = n_ - 1; j >= 0; --j) {
      double& x = b[static_cast<std::size_t>(j)];
      x /= (*this)(j, j);
      for (std::ptrdiff_t i = std::max<std::ptrdiff_t>(0, j - kv_); i < j; ++i) {
        b[static_cast<std::size_t>(i)] -= (*this)(i, j) * x;
      }
    }
  }

 private:
  std::ptrdiff_t n_, kl_, kv_, ld_;
  std::vector<double> ab_;
  std::vector<std::ptrdiff_t> pivot_;
};

// Newton's method on the collocation equations of theta'' = F(theta, theta', t) on a grid.
// Unknowns (theta_0, theta'_0, theta_1, ...). Rows: the start condition, two Hermite-Simpson
// defects per interval, the end condition: a band with two sub- and two superdiagonals.
class CollocationNewton {
 public:
  CollocationNewton(const SaddleDynamics& F, const InversionGrid& grid)
      : F_(F),
        t_(grid.t),
        n_(grid.t.size()),
        m_(static_cast<std::ptrdiff_t>(2 * n_)),
        ls_(F.stable_eigenvalue()),
        lu_(F.unstable_eigenvalue()),
        trim_(F.trim_theta()),
        is_knot_(n_, false),
        theta_(n_, trim_),  // Newton starts from trim
        omega_(n_, 0.0),
        right_(n_),
        left_(n_),
        rhs_(static_cast<std::size_t>(m_)),
        jacobian_(m_, 2, 2) {
    for (std::size_t i : grid.knot_index) is_knot_[i] = true;
  }

  // The Newton system at the current iterate: rhs = -residual and its Jacobian. Throws what F
  // throws.
  void assemble() {
    jacobian_.clear();
    // F one-sided: +1 where a node starts an interval, -1 where a knot ends one.
    for (std::size_t i = 0; i < n_; ++i) {
      right_[i] = sample(F_, theta_[i], omega_[i], t_[i], +1);
      left_[i] = is_knot_[i] ? sample(F_, theta_[i], omega_[i], t_[i], -1) : right_[i];
    }
    assemble_start_row();
    for (std::size_t k = 0; k + 1 < n_; ++k) assemble_interval_rows(k);
    assemble_end_row();
  }

  // Factorises, solves and takes the Newton step. Returns false, and takes no step, if the
  // Newton matrix is singular; else `update` is the step's max |delta theta| (non-finite if any
  // component is).
  bool take_step(double& update) {
    if (!jacobian_.factorize()) return false;
    jacobian_.solve(rhs_);  // rhs is now the Newton step
    update = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      const double d_theta = rhs_[2 * i];
      update = std::isfinite(d_theta) ? std::max(update, std::abs(d_theta)) : d_theta;
      theta_[i] += d_theta;
      omega_[i] += rhs_[2 * i + 1];
    }
    return true;
  }

  std::vector<double>& theta() { return theta_; }
  std::vector<double>& omega() { return omega_; }

 private:
  // Start: no stable component, w_s = (lu theta~ - theta') / (lu - ls) = 0.
  void assemble_start_row() {
    rhs_[0] = -(lu_ * (theta_[0] - trim_) - omega_[0]);
    jacobian_(0, 0) = lu_;
    jacobian_(0, 1) = -1.0;
  }

  // The two Hermite-Simpson defects of interval k (rows 2k+1, 2k+2), the midpoint state
  // eliminated through the cubic Hermite interpolant (compressed form), with their derivatives.
  void assemble_interval_rows(std::size_t k) {
    const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
    const double h = t_[k + 1] - t_[k];
    const Sample& A = right_[k];
    const Sample& B = left_[k + 1];
    // Midpoint state of the cubic Hermite interpolant, then its F (never at a knot).
    const double theta_m =
        0.5 * (theta_[k] + theta_[k + 1]) + h / 8.0 * (omega_[k] - omega_[k + 1]);
    const double omega_m = 0.5 * (omega_[k] + omega_[k + 1]) + h / 8.0 * (A.F - B.F);
    const Sample M = sample(F_, theta_m, omega_m, t_[k] + 0.5 * h, +1);
    const auto r = static_cast<std::ptrdiff_t>(2 * k + 1);
    rhs_[static_cast<std::size_t>(r)] =
        -(theta_[k + 1] - theta_[k] - h / 6.0 * (omega_[k] + 4.0 * omega_m + omega_[k + 1]));
    rhs_[static_cast<std::size_t>(r + 1)] =
        -(omega_[k + 1] - omega_[k] - h / 6.0 * (A.F + 4.0 * M.F + B.F));
    const Eigen::Matrix2d JA = field_jacobian(A), JB = field_jacobian(B), JM = field_jacobian(M);
    const Eigen::Matrix2d dA = -I - h / 6.0 * (JA + 4.0 * JM * (0.5 * I + h / 8.0 * JA));
    const Eigen::Matrix2d dB = I - h / 6.0 * (JB + 4.0 * JM * (0.5 * I - h / 8.0 * JB));
    const auto c = static_cast<std::ptrdiff_t>(2 * k);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 2; ++j) {
        jacobian_(r + i, c + j) = dA(i, j);
        jacobian_(r + i, c + 2 + j) = dB(i, j);
      }
    }
  }

  // End: no unstable component, w_u = (theta' - ls theta~) / (lu - ls) = 0.
  void assemble_end_row() {
    rhs_[static_cast<std::size_t>(m_ - 1)] = -(omega_[n_ - 1] - ls_ * (theta_[n_ - 1] - trim_));
    jacobian_(m_ - 1, m_ - 2) = -ls_;
    jacobian_(m_ - 1, m_ - 1) = 1.0;
  }

  const SaddleDynamics& F_;
  const std::vector<double>& t_;
  std::size_t n_;
  std::ptrdiff_t m_;
  double ls_, lu_, trim_;
  std::vector<bool> is_knot_;
  std::vector<double> theta_, omega_;
  std::vector<Sample> right_, left_;
  std::vector<double> rhs_;
  BandLU jacobian_;
};

// After each Newton step: true once the update is below the tolerance. Throws InversionError, with
// the update history, when the step is not finite, when the update grows (inside its basin
// Newton's updates shrink, quadratically; a growing one means the iterate has left it, and what it
// might still converge to need not be the bounded solution near trim; this also fires when the
// tolerance is below rounding, where the updates stagnate), or at the iteration limit.
bool newton_converged(const std::vector<InversionIteration>& history, const CollocationOptions& o) {
  const int iteration = history.back().iteration;
  const double update = history.back().update_rad;
  if (!std::isfinite(update)) {
    throw InversionError(
        fmt::format("collocation inversion: Newton step {} is not finite; updates:{}", iteration,
                    format_update_history(history)),
        InversionFailure::not_finite, updates_of(history));
  }
  if (update < o.tolerance_rad) return true;
  if (iteration >= 2 && update > history[history.size() - 2].update_rad) {
    throw InversionError(
        fmt::format("collocation inversion: Newton diverges at iteration {} (update {:.3g} rad "
                    "grew; or the "
                    "tolerance {:.3g} is below rounding); updates:{}",
                    iteration, update, o.tolerance_rad, format_update_history(history)),
        InversionFailure::growing, updates_of(history));
  }
  if (iteration == o.max_iterations) {
    throw InversionError(
        fmt::format(
            "collocation inversion: Newton does not converge in {} iterations (update {:.3g} rad > "
            "tolerance {:.3g}); updates:{}",
            iteration, update, o.tolerance_rad, format_update_history(history)),
        InversionFailure::out_of_iterations, updates_of(history));
  }
  return false;
}

}  // namespace

BoundedSolution invert_collocation(const SaddleDynamics& F, const CollocationOptions& o) {
  if (!(o.tolerance_rad > 0.0) || o.max_iterations < 1) {
    throw InputError("collocation inversion: bad options (tolerance > 0, iterations >= 1)");
  }
  BoundedSolution solution;
  solution.method = "collocation";
  solution.trim_theta = F.trim_theta();
  // The grid exactly as invert_picard builds it, so the two coincide node for node.
  solution.grid = inversion_grid_for(F, o.step_s, o.truncation_tolerance);
  CollocationNewton newton(F, solution.grid);
  for (int iteration = 1;; ++iteration) {
    try {
      newton.assemble();
    } catch (const Error& e) {
      throw InversionError(
          fmt::format("collocation inversion: F fails at Newton iterate {}; updates:{}; {}",
                      iteration - 1, format_update_history(solution.history), e.what()),
          InversionFailure::outside_domain, updates_of(solution.history));
    }
    double update = 0.0;
    if (!newton.take_step(update)) {
      throw InversionError(
          fmt::format("collocation inversion: singular Newton matrix at iteration {}; updates:{}",
                      iteration, format_update_history(solution.history)),
          InversionFailure::singular_jacobian, updates_of(solution.history));
    }
    solution.history.push_back({iteration, update, 0.0});
    if (newton_converged(solution.history, o)) break;
  }

  solution.theta = std::move(newton.theta());
  solution.theta_dot = std::move(newton.omega());
  try {
    fill_second_derivatives(F, solution);
    solution.history.back().residual_41 = inversion_residual(F, solution);
  } catch (const Error& e) {
    throw InversionError(
        fmt::format("collocation inversion: F fails at the solution; {}", e.what()),
        InversionFailure::outside_domain, updates_of(solution.history));
  }
  return solution;
}

namespace {
constexpr EnumNames<InversionMethod, 3> kInversionMethodNames{{
    {InversionMethod::picard, "picard"},
    {InversionMethod::collocation, "collocation"},
    {InversionMethod::picard_then_collocation, "picard_then_collocation"},
}};
}  // namespace

const char* to_string(InversionMethod method) {
  return enum_name(kInversionMethodNames, method);
}

std::vector<std::string> inversion_method_names() {
  return enum_name_list(kInversionMethodNames);
}

InversionMethod inversion_method_from_string(std::string_view name) {
  return enum_from_name(kInversionMethodNames, name, "inversion method");
}

BoundedSolution invert_bounded(const SaddleDynamics& dynamics, InversionMethod method,
                               const InversionOptions& options) {
  CollocationOptions collocation;
  collocation.step_s = options.step_s;
  collocation.truncation_tolerance = options.truncation_tolerance;
  if (method == InversionMethod::picard) return invert_picard(dynamics, options);
  if (method == InversionMethod::collocation) return invert_collocation(dynamics, collocation);
  try {
    return invert_picard(dynamics, options);
  } catch (const InversionError& picard) {
    try {
      return invert_collocation(dynamics, collocation);
    } catch (const InversionError& e) {
      throw InversionError(
          fmt::format("Picard failed ({}), and so did collocation ({})", picard.what(), e.what()),
          e.reason(), e.updates_rad());
    }
  }
}

}  // namespace ctol
