// The files a set of rows makes, committed to a result folder whole, and the restart file beside
// that folder.
#pragma once

#include <filesystem>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/sweep/shard.hpp"
#include "ctol/sweep/sweep_study.hpp"

namespace ctol {

// Writes the results of `rows` (sorted by index) to `folder`: rows.jsonl (one row per line),
// the study's table, and metrics.json ({"sweep": study, fingerprint, cases, rows, shard when
// count > 1; "settings"; "summary"}), each to a temporary and renamed.
void write_sweep_results(const SweepStudy& study, const Shard& shard,
                         const std::vector<nlohmann::json>& rows,
                         const std::filesystem::path& folder);

// Writes the results of `rows` into the result folder `out` as one commit (ResultFolder: the
// files go to a staging folder that replaces `out` whole, so `out` never holds a mix of runs).
// A `partial_file` given is removed right after the commit, with SIGTERM, SIGINT and SIGHUP held
// back from the commit until it is gone.
void commit_sweep_results(const SweepStudy& study, const Shard& shard,
                          const std::vector<nlohmann::json>& rows, const std::filesystem::path& out,
                          const std::filesystem::path& partial_file = {});

// The restart file of a sweep into result folder `out`: beside it, `<out>.partial.jsonl` (inside
// it would be lost when the folder is replaced whole, and would make it a folder of no run).
// `out` is normalised first (result_folder_path): "--out ." or "D/sub/.." name the folder they
// resolve to, and the file lands beside that folder.
std::filesystem::path sweep_partial_file(const std::filesystem::path& out);

// Removes the restart file beside `out` when `out` already holds that run committed whole (the
// study, fingerprint and shard of its header are those of out/metrics.json, with every row of the
// shard): a kill between the commit and the removal leaves it, and it would refuse a later run
// of other settings. Returns whether it removed one.
bool remove_committed_partial_file(const std::filesystem::path& out);

}  // namespace ctol
