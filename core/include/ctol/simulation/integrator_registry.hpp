// Integrators by name, each with its default tolerances: CVODE Adams and BDF, the ARKODE
// explicit Runge-Kutta tables, the suite's DOP853. Each registers itself with one statement
// (CTOL_REGISTER(IntegratorRegistry, {...})), and `--integrator NAME` chooses one.
#pragma once

#include <functional>
#include <string>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/registry.hpp"
#include "ctol/simulation/ode_integrator.hpp"

namespace ctol {

struct IntegratorType {
  static constexpr const char* kind = "integrator";
  std::string name{};
  std::string summary{};
  ParameterList parameters{};
  // Gets the parameters checked against `parameters`, every default filled in.
  std::function<OdeOptions(const nlohmann::json&)> make{};
  int rank = 100;
};

using IntegratorRegistry = Registry<IntegratorType>;

// The options of integrator `name` with `parameters` (path: their JSON path, for errors).
// InputError for an unknown name, ParameterError for a bad parameter.
OdeOptions integrator_options(const std::string& name, const nlohmann::json& parameters,
                              const std::string& path = "parameters");

// The registered name of these options' method ("cvode_adams", ...).
std::string integrator_name(const OdeOptions& options);

}  // namespace ctol
