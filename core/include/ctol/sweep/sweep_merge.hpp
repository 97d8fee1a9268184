// Shards of a study, run apart, combined into the results of one run.
#pragma once

#include <filesystem>
#include <vector>

#include "ctol/sweep/sweep_study.hpp"

namespace ctol {

// Combines shard folders written by write_sweep_results into result folder `out` (one commit),
// byte for byte what one unsharded run writes. Throws InputError (one line) when the folders are
// of different studies or settings, a field of a metrics.json is missing, of the wrong type or
// out of its range (a shard count of 0, an index past it, a shard fingerprint that does not
// match), a shard is missing or twice, a row is missing, or the study has more than
// kMaxCasesPerRun cases.
void merge_sweep_folders(const std::vector<std::filesystem::path>& shards,
                         const std::filesystem::path& out, const StudyFactory& make_study);

}  // namespace ctol
