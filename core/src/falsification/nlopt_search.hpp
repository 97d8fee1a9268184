// The falsifiers' glue to NLopt (private to the core): one derivative-free algorithm minimising a
// session's robustness over the unit cube [0, 1]^n, restarted from a random point whenever it
// returns before the session is done.
#pragma once

#include <cstdint>
#include <functional>

#include <nlopt.h>

#include "ctol/falsification/falsifier.hpp"

namespace ctol::detail {

// Sets an algorithm's own options (population, initial step, tolerances) on a fresh nlopt_opt
// whose bounds, objective and evaluation limit are already set; `start` is its start point.
using NloptConfigure = std::function<void(nlopt_opt opt, const std::vector<double>& start)>;

// Runs `algorithm` from random starts until session.done(). Each start draws its point from
// CaseRandom(seed, 1) and seeds NLopt's random numbers from the same stream; NLopt keeps them
// per thread, so a run is the same whichever threads run beside it. Each start may spend what
// the session has left. Error naming the algorithm for an NLopt failure (invalid arguments, out
// of memory, ...); what the robustness function throws passes through unchanged.
void nlopt_search(SearchSession& session, nlopt_algorithm algorithm, std::uint64_t seed,
                  const NloptConfigure& configure);

// Throws Error naming the algorithm, the call and the code unless `result` is NLOPT_SUCCESS.
void check_nlopt_setting(nlopt_result result, nlopt_opt opt, const char* call);

}  // namespace ctol::detail
