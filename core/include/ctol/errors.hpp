// Exceptions of the suite. Each carries what went wrong and where (time, state, parameter) in
// its message, so a program can print e.what() as one clear line and exit non-zero.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>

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

// The stable inversion did not produce a bounded solution.
class InversionError : public Error {
 public:
  using Error::Error;
};

}  // namespace ctol
