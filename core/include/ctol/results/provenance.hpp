// Where a result came from: the suite's version and git commit, the compiler and its flags, the
// libraries it was built against, the machine, the date and the command line. Every
// metrics.json carries this block under "provenance", so a results folder copied away still
// says what made it (docs/report.md).
#pragma once

#include <nlohmann/json_fwd.hpp>

namespace ctol {

// The key under which a results file holds its provenance block.
inline constexpr const char* kProvenanceKey = "provenance";

// The provenance of this process, now:
//   suite      {name, version, commit, dirty}: commit is the 40-digit hash of the source tree at
//              build time ("unknown" outside a git checkout, then dirty is null); dirty says the
//              tree had uncommitted changes
//   build      {compiler, build_type, flags}
//   libraries  {sundials, eigen, fmt, nlohmann_json, cli11}: from their version macros
//   machine    {cpu, cores}: /proc/cpuinfo's model name and the hardware threads
//   date_utc   ISO 8601, seconds, "Z"
//   command_line  the program's arguments, argv[0] first (/proc/self/cmdline)
nlohmann::json provenance();

// `document` with provenance() under kProvenanceKey: what a program writes as its metrics.json.
nlohmann::json with_provenance(nlohmann::json document);

// `document` without its provenance block: what two results files are compared by when only
// their numbers and settings must agree (threads against MPI, shards merged against one run).
nlohmann::json without_provenance(nlohmann::json document);

}  // namespace ctol
