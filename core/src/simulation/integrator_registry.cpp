#include "ctol/simulation/integrator_registry.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace ctol {
namespace {

using nlohmann::json;

// The smallest largest step a scenario may ask for: below it the step is lost in the rounding of
// the time (1e-9 s is 1e-13 of the longest run).
constexpr double kMinMaxStepS = 1e-9;

// The tolerances of the figures (simulation.hpp's defaults) for every method: a change of
// method alone then changes no accuracy request.
ParameterList tolerance_parameters() {
  const OdeOptions defaults;
  return {{.name = "relative_tolerance",
           .default_value = defaults.relative_tolerance,
           .description = "relative tolerance",
           .minimum = 1e-14,
           .maximum = 1e-3},
          {.name = "absolute_tolerance",
           .default_value = defaults.absolute_tolerance,
           .description = "absolute tolerance, scaled units",
           .minimum = 0.0,
           .maximum = 1.0,
           .minimum_excluded = true},
          {.name = "max_step",
           .default_value = defaults.max_step,
           .description = "largest step, s (0: no limit; otherwise at least 1e-9)",
           .minimum = 0.0,
           .maximum = 1e4}};
}

ParameterList cvode_parameters(int top_order) {
  ParameterList list = tolerance_parameters();
  list.push_back({.name = "nonlinear_solver",
                  .type = ParameterType::text,
                  .default_value = std::string("newton"),
                  .description = "newton (dense direct linear solver) or fixed_point",
                  .choices = {"newton", "fixed_point"}});
  list.push_back({.name = "max_order",
                  .default_value = static_cast<double>(top_order),
                  .description = "largest order of the method",
                  .minimum = 1.0,
                  .maximum = static_cast<double>(top_order)});
  return list;
}

OdeOptions tolerances_from(const json& p, OdeMethod method) {
  OdeOptions o;
  o.method = method;
  o.relative_tolerance = p["relative_tolerance"].get<double>();
  o.absolute_tolerance = p["absolute_tolerance"].get<double>();
  o.max_step = p["max_step"].get<double>();
  if (o.max_step != 0.0 && o.max_step < kMinMaxStepS) {
    throw ParameterError("max_step", fmt::format("{} is out of range: must be 0 (no limit) or "
                                                 "at least {:g} s",
                                                 p["max_step"].dump(), kMinMaxStepS));
  }
  return o;
}

OdeOptions cvode_from(const json& p, OdeMethod method, int top_order) {
  OdeOptions o = tolerances_from(p, method);
  o.nonlinear_solver = p["nonlinear_solver"].get<std::string>() == "fixed_point"
                           ? OdeNonlinearSolver::fixed_point
                           : OdeNonlinearSolver::newton;
  const double order = p["max_order"].get<double>();
  if (order != static_cast<int>(order)) {
    throw InputError("max_order must be a whole number");
  }
  // 0 keeps CVODE's default, its top order: the figures' setting, and the same numbers.
  o.max_order = static_cast<int>(order) == top_order ? 0 : static_cast<int>(order);
  return o;
}

ParameterList verner_parameters() {
  ParameterList list = tolerance_parameters();
  list.push_back({.name = "interpolant",
                  .type = ParameterType::text,
                  .default_value = std::string("method"),
                  .description = "outputs inside a step: method (the pair's 7th-order interpolant, "
                                 "5 evaluations), free (order 5, none) or hermite (quintic "
                                 "Hermite over two steps, none)",
                  .choices = {"method", "free", "hermite"}});
  return list;
}

OdeOptions verner_from(const json& p) {
  OdeOptions o = tolerances_from(p, OdeMethod::verner7);
  const std::string interpolant = p["interpolant"].get<std::string>();
  o.interpolant = interpolant == "free"      ? OdeInterpolant::free
                  : interpolant == "hermite" ? OdeInterpolant::hermite
                                             : OdeInterpolant::method;
  return o;
}

OdeOptions erk_from(const json& p, ErkTable table) {
  OdeOptions o = tolerances_from(p, OdeMethod::arkode_erk);
  o.erk_table = table;
  return o;
}

}  // namespace

OdeOptions integrator_options(const std::string& name, const json& parameters,
                              const std::string& path) {
  const IntegratorType& entry = IntegratorRegistry::instance().find(name);
  const json checked = checked_parameters(parameters, entry.parameters, path);
  try {
    return entry.make(checked);
  } catch (const ParameterError& e) {  // at a path inside the parameters
    throw ParameterError(json_path(path, e.path()), e.reason());
  } catch (const InputError& e) {
    throw ParameterError(path, e.what());
  }
}

std::string integrator_name(const OdeOptions& options) {
  switch (options.method) {
    case OdeMethod::adams:
      return "cvode_adams";
    case OdeMethod::bdf:
      return "cvode_bdf";
    case OdeMethod::arkode_erk:
      return options.erk_table == ErkTable::fehlberg_13_7_8 ? "arkode_fehlberg"
                                                            : "arkode_dormand_prince";
    case OdeMethod::verner7:
      return "verner7";
    case OdeMethod::dop853:
      break;
  }
  return "dop853";
}

CTOL_REGISTER(IntegratorRegistry,
              {.name = "cvode_adams",
               .summary = "SUNDIALS CVODE, Adams-Moulton orders 1-12: the figures' integrator",
               .parameters = cvode_parameters(12),
               .make = [](const json& p) { return cvode_from(p, OdeMethod::adams, 12); },
               .rank = 10});
CTOL_REGISTER(IntegratorRegistry,
              {.name = "cvode_bdf",
               .summary = "SUNDIALS CVODE, BDF orders 1-5, for stiff problems",
               .parameters = cvode_parameters(5),
               .make = [](const json& p) { return cvode_from(p, OdeMethod::bdf, 5); },
               .rank = 20});
CTOL_REGISTER(IntegratorRegistry,
              {.name = "arkode_dormand_prince",
               .summary = "SUNDIALS ARKODE explicit Runge-Kutta, Dormand-Prince 7-4-5",
               .parameters = tolerance_parameters(),
               .make = [](const json& p) { return erk_from(p, ErkTable::dormand_prince_7_4_5); },
               .rank = 30});
CTOL_REGISTER(IntegratorRegistry,
              {.name = "arkode_fehlberg",
               .summary = "SUNDIALS ARKODE explicit Runge-Kutta, Fehlberg 13-7-8",
               .parameters = tolerance_parameters(),
               .make = [](const json& p) { return erk_from(p, ErkTable::fehlberg_13_7_8); },
               .rank = 40});
CTOL_REGISTER(IntegratorRegistry,
              {.name = "dop853",
               .summary = "the suite's Dormand-Prince 8(5,3) with 7th-order dense output",
               .parameters = tolerance_parameters(),
               .make = [](const json& p) { return tolerances_from(p, OdeMethod::dop853); },
               .rank = 50});
CTOL_REGISTER(
    IntegratorRegistry,
    {.name = "verner7",
     .summary = "the suite's Verner 7(6), most efficient pair, with 7th-order dense output",
     .parameters = verner_parameters(),
     .make = [](const json& p) { return verner_from(p); },
     .rank = 60});

}  // namespace ctol
