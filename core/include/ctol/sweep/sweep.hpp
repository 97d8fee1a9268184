// Studies at scale: a sweep runs many independent cases on every core, restartably, in shards
// across machines, and always gives the same rows, because each row is a pure function of the
// study's settings and the case index (never of the thread, the shard or the order of work).
// This header gathers the sweep layer's parts, one header each.
#pragma once

#include "ctol/sweep/case_random.hpp"
#include "ctol/sweep/option_values.hpp"
#include "ctol/sweep/run_class.hpp"
#include "ctol/sweep/shard.hpp"
#include "ctol/sweep/study_integrator.hpp"
#include "ctol/sweep/sweep_case.hpp"
#include "ctol/sweep/sweep_merge.hpp"
#include "ctol/sweep/sweep_results.hpp"
#include "ctol/sweep/sweep_run.hpp"
#include "ctol/sweep/sweep_study.hpp"
