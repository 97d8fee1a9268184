// The largest input file a person writes for the suite: an aircraft file, a scenario, a ground
// profile. Each is a few kB, so a larger file is refused before it is parsed.
#pragma once

#include <cstddef>

namespace ctol {

inline constexpr std::size_t kMaxInputFileBytes = std::size_t{1} << 20;  // 1 MiB

}  // namespace ctol
