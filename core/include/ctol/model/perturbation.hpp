// Model mismatch: an aircraft whose aerodynamic coefficients are off their nominal values by
// given factors, for robustness studies (the controller stays designed on the nominal data).
#pragma once

#include <array>
#include <string>
#include <string_view>

#include "ctol/model/aircraft.hpp"

namespace ctol {

// The coefficients a robustness study perturbs, in this order: CL_alpha, CL0, CD0, Cm_alpha,
// Cm_q, Cm_alphadot, CL_delta_e, Cm_delta_e (the lift, drag and moment data that set the
// scaled model; mass, geometry and air are taken as known).
constexpr std::size_t kPerturbedCoefficients = 8;
using AerodynamicFactors = std::array<double, kPerturbedCoefficients>;
const std::array<const char*, kPerturbedCoefficients>& perturbed_coefficient_names();

// Lognormal factors exp(sigma z_i), one independent standard normal z_i per coefficient: the
// median is 1 and the sign of every coefficient is kept.
AerodynamicFactors lognormal_factors(double sigma,
                                     const std::array<double, kPerturbedCoefficients>& z);

// The aircraft with each perturbed coefficient multiplied by its factor; `label` goes into the
// name and every changed source ("x1.0523 (label) of: ..."). Throws InputError when a factor is
// not positive and finite, or the result is not a usable model (validate, scale).
AircraftData perturb(const AircraftData& aircraft, const AerodynamicFactors& factors,
                     std::string_view label);

}  // namespace ctol
