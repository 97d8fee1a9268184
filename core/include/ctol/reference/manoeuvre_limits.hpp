// The largest manoeuvre the suite flies: one definition for the commands, the scenarios, the
// studies and the programs, so that every reader of a duration or a height refuses the same.
#pragma once

namespace ctol {

// The longest manoeuvre, s. It bounds time, memory and output: 1e4 s at the 0.01 s output step
// is 1e6 trajectory rows per run (about 290 MB of CSV) and 1e6 inversion nodes; fig6 --duration
// 1e4 takes about 20 s and 680 MB (measured).
inline constexpr double kMaxDurationS = 1e4;

// The largest height change of a manoeuvre, m, up or down: 1e5 m is about where the atmosphere
// ends, so a bigger climb is no manoeuvre of this model.
inline constexpr double kMaxHeightM = 1e5;

}  // namespace ctol
