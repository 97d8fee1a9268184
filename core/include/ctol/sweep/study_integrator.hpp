// The integrator of each run of a study, chosen by the study's integrator setting.
#pragma once

#include <string>
#include <string_view>

#include "ctol/simulation/ode_integrator.hpp"

namespace ctol {

// The relative tolerances at which the suite's explicit methods are at least as accurate as the
// figures' setting (CVODE Adams, rtol 1e-10) on the Fig 2 and Fig 6 runs: the largest deviation
// of their total error from an rtol 1e-13 reference is below the figures' setting's, on both runs
// (tests/test_equal_accuracy.cpp; the work-precision data in docs/performance.md).
inline constexpr double verner7_equal_accuracy_rtol = 1e-6;
inline constexpr double dop853_equal_accuracy_rtol = 1e-8;
// verner7 with its free interpolant (OdeInterpolant::free) on the Fig 6 run alone: at least as
// accurate there at rtol 1e-5 (on Fig 2 it needs 10^-7.5, more work than the pair's own
// interpolant).
inline constexpr double verner7_free_feedforward_equal_accuracy_rtol = 1e-5;

// A study's integrator setting is a registered integrator's name (every run with its default
// tolerances) or this one: per run, the fastest setting at least as accurate as the figures':
// verner7 at verner7_equal_accuracy_rtol for feedback-only runs; cvode_adams at rtol 1e-10, the
// figures' own, for runs with a feedforward, whose theta*(t) (a quintic Hermite on a 0.01 s grid)
// holds the high-order methods to small steps.
inline constexpr std::string_view fastest_equal_accuracy = "fastest_equal_accuracy";
// The integrator of one run of a study under `setting`; InputError for an unknown name.
OdeOptions study_integrator(const std::string& setting, bool with_feedforward);

}  // namespace ctol
