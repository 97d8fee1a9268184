// Exceptions of the suite. Each carries what went wrong and where (time, state, parameter) in
// its message, so a program can print e.what() as one clear line and exit non-zero; what other
// code decides on (a failure's kind, a time, an update history) it carries as data, never only
// in the message.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ctol {

// Base of every error the suite throws on purpose.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Bad user input: an aircraft file, a parameter, a command-line value.
class InputError : public Error {
 public:
  using Error::Error;
};

// A controller design that cannot be done (CARE without a stabilising solution, ...).
class DesignError : public Error {
 public:
  using Error::Error;
};

// The control transform has no physical solution at this state and demand.
class TransformError : public Error {
 public:
  using Error::Error;
};

// Why a closed-loop run stopped early: what a sweep classifies its failures by.
enum class SimulationFailure {
  integrator,            // the ODE solver failed (step size underflow, non-finite values, ...)
  diverged,              // pitch or tracking error past the divergence limits of the run
  transform_infeasible,  // the control transform (13)-(14) has no physical solution
};

// An integration that failed or a closed loop that diverged, with the kind and the time.
class SimulationError : public Error {
 public:
  explicit SimulationError(const std::string& what,
                           SimulationFailure kind = SimulationFailure::integrator,
                           std::optional<double> time_s = std::nullopt)
      : Error(what), kind_(kind), time_s_(time_s) {}
  SimulationFailure kind() const { return kind_; }
  std::optional<double> time_s() const { return time_s_; }

 private:
  SimulationFailure kind_;
  std::optional<double> time_s_;
};

// "integrator", "diverged" or "transform_infeasible".
inline const char* to_string(SimulationFailure kind) {
  switch (kind) {
    case SimulationFailure::diverged:
      return "diverged";
    case SimulationFailure::transform_infeasible:
      return "transform_infeasible";
    case SimulationFailure::integrator:
      break;
  }
  return "integrator";
}

// Why the stable inversion gave no bounded solution: what a study classifies its failures by.
enum class InversionFailure {
  not_saddle,         // the zero dynamics linearised at trim are not a saddle
  command_not_level,  // the command is not level flight at the reference speed at both ends
  outside_domain,     // an iterate where the transform (13)-(14) has no solution (F undefined)
  not_finite,         // an iterate or a Newton step that is not finite
  growing,            // the updates grow: the iteration has left its basin
  out_of_iterations,  // the iteration limit was reached while the updates still shrank
  singular_jacobian,  // Newton's collocation matrix is singular
};

// "not_saddle", "command_not_level", "outside_domain", "not_finite", "growing",
// "out_of_iterations" or "singular_jacobian".
inline const char* to_string(InversionFailure reason) {
  switch (reason) {
    case InversionFailure::not_saddle:
      return "not_saddle";
    case InversionFailure::command_not_level:
      return "command_not_level";
    case InversionFailure::outside_domain:
      return "outside_domain";
    case InversionFailure::not_finite:
      return "not_finite";
    case InversionFailure::growing:
      return "growing";
    case InversionFailure::out_of_iterations:
      return "out_of_iterations";
    case InversionFailure::singular_jacobian:
      break;
  }
  return "singular_jacobian";
}

// The stable inversion did not produce a bounded solution: the reason and the update of every
// iteration taken (rad; the k-th entry is iteration k + 1), empty when it stopped before one.
class InversionError : public Error {
 public:
  InversionError(const std::string& what, InversionFailure reason,
                 std::vector<double> updates_rad = {})
      : Error(what), reason_(reason), updates_rad_(std::move(updates_rad)) {}
  InversionFailure reason() const { return reason_; }
  const std::vector<double>& updates_rad() const { return updates_rad_; }

 private:
  InversionFailure reason_;
  std::vector<double> updates_rad_;
};

// A result that is numerically meaningless (a value not finite or past its bound), refused
// before anything is written: which check, the JSON pointer or quantity, and the value.
class HealthCheckError : public Error {
 public:
  HealthCheckError(const std::string& what, std::string check, double value)
      : Error(what), check_(std::move(check)), value_(value) {}
  const std::string& check() const { return check_; }
  double value() const { return value_; }

 private:
  std::string check_;
  double value_;
};

}  // namespace ctol
