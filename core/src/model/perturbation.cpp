#include "ctol/model/perturbation.hpp"

#include <cmath>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

using Member = SourcedValue AircraftData::*;

constexpr std::array<Member, kPerturbedCoefficients> kMembers = {
    &AircraftData::CL_alpha,   &AircraftData::CL0,       &AircraftData::CD0,
    &AircraftData::Cm_alpha,   &AircraftData::Cm_q,      &AircraftData::Cm_alphadot,
    &AircraftData::CL_delta_e, &AircraftData::Cm_delta_e};

}  // namespace

const std::array<const char*, kPerturbedCoefficients>& perturbed_coefficient_names() {
  static const std::array<const char*, kPerturbedCoefficients> names = {
      "CL_alpha", "CL0", "CD0", "Cm_alpha", "Cm_q", "Cm_alphadot", "CL_delta_e", "Cm_delta_e"};
  return names;
}

AerodynamicFactors lognormal_factors(double sigma,
                                     const std::array<double, kPerturbedCoefficients>& z) {
  if (!(sigma >= 0.0) || !std::isfinite(sigma)) {
    throw InputError(fmt::format("perturbation: sigma {} must be finite and >= 0", sigma));
  }
  AerodynamicFactors factors{};
  for (std::size_t i = 0; i < factors.size(); ++i) factors[i] = std::exp(sigma * z[i]);
  return factors;
}

AircraftData perturb(const AircraftData& aircraft, const AerodynamicFactors& factors,
                     std::string_view label) {
  AircraftData perturbed = aircraft;
  perturbed.name = fmt::format("{}, {}", aircraft.name, label);
  for (std::size_t i = 0; i < factors.size(); ++i) {
    const double f = factors[i];
    if (!(f > 0.0) || !std::isfinite(f)) {
      throw InputError(fmt::format("perturbation: factor {} of '{}' must be positive and finite", f,
                                   perturbed_coefficient_names()[i]));
    }
    SourcedValue& value = perturbed.*kMembers[i];
    value.value *= f;
    value.source = fmt::format("x{:.6g} ({}) of: {}", f, label, value.source);
  }
  scale(perturbed);  // validates, and refuses data the model cannot use
  return perturbed;
}

}  // namespace ctol
