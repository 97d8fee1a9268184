// Noncausal stable inversion of the internal dynamics, eqs (40)-(42): the bounded pitch
// trajectory theta*(t) on the whole real line that makes the outputs follow the command exactly.
#pragma once

#include <functional>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "ctol/control/tracking_controller.hpp"
#include "ctol/reference/commands.hpp"

namespace ctol {

// Eqs (41)-(42): theta*'' when (x, z) = (x_c, z_c) exactly, i.e. the state
// (x_c, x_c', z_c, z_c', theta, theta') with demand (x_c'', z_c'') through the derived transform
// (13)-(14). (The printed (41) drops the (K2/m) v theta' term and has the thrust-term slip of
// (13); see docs/reconstruction.md.) `command` is in SI, as Command::at returns it.
double internal_dynamics(const ScaledModel& model, const CommandPoint& command, double theta,
                         double theta_dot);
// Both controls of exact tracking at that pitch state: u_x* of eq (42) and u_m* = theta*''.
Controls exact_tracking_controls(const ScaledModel& model, const CommandPoint& command,
                                 double theta, double theta_dot);

// Second-order internal dynamics theta'' = F(theta, theta', t) whose linearisation at the level
// trim theta0 (the limit t -> -inf) is a saddle: what a stable inversion method needs to know.
class SaddleDynamics {
 public:
  virtual ~SaddleDynamics() = default;
  // theta'' at t. side = -1 takes the left limit at t (for a breakpoint), +1 the value at t.
  virtual double operator()(double theta, double theta_dot, double t, int side = +1) const = 0;
  // Instants where F jumps; the manoeuvre lies between the first and the last.
  virtual std::vector<double> breakpoints() const = 0;
  // F at fixed points (t_i, side_i) for pitch states that change from call to call (one Picard
  // iterate after another): out[i] = F(theta[i], theta_dot[i], t_i, side_i). An evaluation may
  // keep scratch space of its own, so one thread uses it at a time.
  class PointEvaluation {
   public:
    virtual ~PointEvaluation() = default;
    // The points first, ..., first + theta.size() - 1 (theta, theta_dot and out as long, at most
    // size() - first): out[j] = F(theta[j], theta_dot[j], t_first+j, side_first+j). A window
    // that is part of a grid evaluates its own points of the grid's prepared ones.
    virtual void evaluate_range(std::size_t first, std::span<const double> theta,
                                std::span<const double> theta_dot, std::span<double> out) = 0;
    // Every point: theta, theta_dot and out have one entry per point, or more (the rest unread
    // and untouched).
    void evaluate(std::span<const double> theta, std::span<const double> theta_dot,
                  std::span<double> out) {
      evaluate_range(0, theta.first(size_), theta_dot.first(size_), out.first(size_));
    }
    // The same, sizing out.
    void operator()(const std::vector<double>& theta, const std::vector<double>& theta_dot,
                    std::vector<double>& out);
    std::size_t size() const { return size_; }

   protected:
    explicit PointEvaluation(std::size_t size) : size_(size) {}

   private:
    std::size_t size_;
  };
  // The default calls operator() point by point; InternalDynamics computes what depends on t
  // alone (the command and its flight path) once, here. The result refers to *this.
  virtual std::unique_ptr<PointEvaluation> at_points(std::vector<double> t,
                                                     std::vector<int> side) const;
  double trim_theta() const { return trim_theta_; }
  // theta~'' = a43 theta~ + a44 theta~' at trim, theta~ = theta - trim_theta.
  double a43() const { return a43_; }
  double a44() const { return a44_; }
  // The saddle: stable_eigenvalue < 0 < unstable_eigenvalue.
  double stable_eigenvalue() const { return stable_; }
  double unstable_eigenvalue() const { return unstable_; }

 protected:
  // Throws InversionError unless (a43, a44) is a saddle.
  void set_linearisation(double trim_theta, double a43, double a44);

 private:
  double trim_theta_ = 0.0, a43_ = 0.0, a44_ = 0.0, stable_ = 0.0, unstable_ = 0.0;
};

// The aircraft's internal dynamics (41)-(42) along a command, with the command's one-sided
// values at its breakpoints, linearised at the trim of the level speed before the manoeuvre.
class InternalDynamics final : public SaddleDynamics {
 public:
  // `reference_speed_mps` is the level speed before the manoeuvre (Command::at(t -> -inf));
  // the trim there is the linearisation point. The command is shared, immutable.
  InternalDynamics(const ScaledModel& model, std::shared_ptr<const Command> command,
                   double reference_speed_mps);
  double operator()(double theta, double theta_dot, double t, int side = +1) const override;
  std::vector<double> breakpoints() const override { return command_->breakpoints(); }
  // Same values as operator(), bit for bit: the command, its flight path and every term of the
  // transform that depends on t alone are computed once per point; each call pays alpha =
  // theta - gamma, its sine and cosine and the terms in alpha and theta'.
  std::unique_ptr<PointEvaluation> at_points(std::vector<double> t,
                                             std::vector<int> side) const override;
  const ScaledModel& model() const { return model_; }
  const Command& command() const { return *command_; }

 private:
  ScaledModel model_;
  std::shared_ptr<const Command> command_;
};

// theta~'' = a43 theta~ + a44 theta~' + forcing(t): a linear saddle, for tests and benchmarks of
// the inversion methods against closed-form bounded solutions.
class LinearSaddle final : public SaddleDynamics {
 public:
  LinearSaddle(double trim_theta, double a43, double a44, std::function<double(double)> forcing,
               std::vector<double> breakpoints);
  double operator()(double theta, double theta_dot, double t, int side = +1) const override;
  std::vector<double> breakpoints() const override { return breakpoints_; }

 private:
  std::function<double(double)> forcing_;
  std::vector<double> breakpoints_;
};

// A time grid for an inversion: uniform steps of about `step_s` on each segment between
// consecutive knots [start, breakpoints..., end], the knots themselves being nodes.
struct InversionGrid {
  std::vector<double> t;                // all nodes, increasing
  std::vector<std::size_t> knot_index;  // index in t of every knot (first 0, last t.size()-1)
};
InversionGrid make_inversion_grid(double start, double end, const std::vector<double>& breakpoints,
                                  double step_s);

// The horizon before the first and after the last breakpoint for which the saddle's decay,
// exp(-|lambda| T), brings the truncation error below `relative_tolerance`.
struct InversionHorizon {
  double before_s = 0.0;
  double after_s = 0.0;
};
InversionHorizon choose_horizon(const SaddleDynamics& dynamics, double relative_tolerance);

// The grid every inversion method uses: the horizon of choose_horizon around the first and last
// breakpoint of the dynamics, with nodes on every breakpoint.
InversionGrid inversion_grid_for(const SaddleDynamics& dynamics, double step_s,
                                 double truncation_tolerance);

struct InversionOptions {
  double step_s = 0.01;                 // grid step
  double tolerance_rad = 1e-10;         // stop when max |theta_{k+1} - theta_k| is below it
  double truncation_tolerance = 1e-13;  // relative, sets the horizon (choose_horizon)
  int max_iterations = 60;
  int stencil_points = 6;        // polynomial order + 1 of the Picard quadrature
  bool compute_residual = true;  // eq (41) on every iterate, from the F each iteration evaluates
};

struct InversionIteration {
  int iteration = 0;
  double update_rad = 0.0;   // max |theta_k - theta_{k-1}| over the grid
  double residual_41 = 0.0;  // independent residual of eq (41), rad/s^2 (inversion_residual)
};

// The bounded solution on a grid: theta*, theta*' at every node, and theta*'' on each side of
// every node (they differ only at breakpoints, where the command's z_c'' jumps).
struct BoundedSolution {
  InversionGrid grid;
  std::vector<double> theta, theta_dot, theta_ddot_left, theta_ddot_right;
  std::vector<InversionIteration> history;
  double trim_theta = 0.0;
  std::string method;
};

// The first iterate of a Picard iteration on a grid, for a problem near one already solved (a
// preview's windows, preview_inversion.hpp): sets theta and theta' at the grid's nodes (spans as
// long as the grid, holding trim when it is called), so that the iteration only corrects them.
// Empty: the iteration starts from trim.
using FirstIterate = std::function<void(const InversionGrid& grid, std::span<double> theta,
                                        std::span<double> theta_dot)>;

// Sets theta_ddot_left/right of `solution` from F at its grid values (one-sided at breakpoints).
void fill_second_derivatives(const SaddleDynamics& dynamics, BoundedSolution& solution);

// Devasia, Chen and Paden (1996) Picard iteration: each step solves the linear saddle with the
// noncausal kernel (stable mode forward from the start, unstable mode backward from the end)
// for the nonlinear remainder of the previous iterate. Throws InversionError with the history
// when the update does not fall below the tolerance in max_iterations, or grows.
BoundedSolution invert_picard(const SaddleDynamics& dynamics, const InversionOptions& options = {});

// Independent residual of eq (41) on a solution: max over the nodes of
// |theta'' by 4th-order finite differences of theta  -  F(theta, theta', t)| and of
// |theta' by finite differences - theta'| (scaled by the saddle's rate), using only the grid
// values.
double inversion_residual(const SaddleDynamics& dynamics, const BoundedSolution& solution);

// theta*(t), theta*'(t) between the nodes: a quintic Hermite on (theta, theta', theta'') of each
// interval; level trim outside the grid. Used as the feedforward reference of eq (44).
class BoundedPitchReference final : public PitchReference {
 public:
  explicit BoundedPitchReference(BoundedSolution solution);
  PitchReferencePoint at(double t) const override;
  nlohmann::json describe() const override;
  double theta_ddot(double t) const;
  const BoundedSolution& solution() const { return solution_; }

 private:
  // The interval [t_i, t_{i+1}) that holds t, front < t < back (right-continuous at knots).
  std::size_t interval_of(double t) const;

  BoundedSolution solution_;
  double uniform_step_hint_;
};

nlohmann::json to_json(const InversionIteration& iteration);

}  // namespace ctol
