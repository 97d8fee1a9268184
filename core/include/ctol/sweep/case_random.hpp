// Deterministic randomness: the numbers a case draws depend on the seed and the case alone.
#pragma once

#include <cstdint>

namespace ctol {

// SplitMix64 (Steele, Lea, Flood 2014) seeded by (seed, case index) only, so a case draws the
// same numbers whichever thread, rank or shard runs it. Normals by Box-Muller from its own
// uniforms: no std:: distribution, whose algorithm differs between standard libraries.
class CaseRandom {
 public:
  CaseRandom(std::uint64_t seed, std::uint64_t case_index);
  std::uint64_t next();
  double uniform();  // in (0, 1), 53 random bits
  double normal();   // N(0, 1)

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace ctol
