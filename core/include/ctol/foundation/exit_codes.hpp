// The exit codes of the suite's programs: what a script or a CI step reads of a run.
#pragma once

namespace ctol {

inline constexpr int kSucceeded = 0;
inline constexpr int kRunFailed = 1;       // an error of the run, a failed check or comparison
inline constexpr int kBadCommandLine = 2;  // an unknown option, a bad value: nothing was run

}  // namespace ctol
