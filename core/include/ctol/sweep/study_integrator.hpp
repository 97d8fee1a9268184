// The integrator of each run of a study, chosen by the study's integrator setting.
#pragma once

#include <string>
#include <string_view>

#include "ctol/simulation/ode_integrator.hpp"

namespace ctol {

// A study's integrator setting is a registered integrator's name (every run with its default
// tolerances) or this one: per run, the fastest setting that the work-precision data shows to be
// at least as accurate as the figures' (docs/performance.md): verner7 at rtol 10^-5.5 for
// feedback-only runs; cvode_adams at rtol 1e-10, the figures' own, for runs with a feedforward,
// whose theta*(t) (a quintic Hermite on a 0.01 s grid) holds the high-order methods to small steps.
inline constexpr std::string_view fastest_equal_accuracy = "fastest_equal_accuracy";
// The integrator of one run of a study under `setting`; InputError for an unknown name.
OdeOptions study_integrator(const std::string& setting, bool with_feedforward);

}  // namespace ctol
