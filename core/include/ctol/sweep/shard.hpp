// The size of a study and the part of its cases one run holds: a shard, the cases with index = I
// (mod N), run on one machine after another or on many.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace ctol {

// A sweep keeps the row of every case it runs in memory until it commits them (about 12 kB of
// memory per envelope row and 8 kB per robustness row: 1e5 rows are about 1.2 GB), and its
// bookkeeping grows with the cases of the study. Beyond these a study
// is refused before any work: a larger one runs in shards (--shard I/N) of at most
// kMaxCasesPerRun cases each, on one machine after another or on many.
inline constexpr std::uint64_t kMaxStudyCases = 1'000'000'000;
inline constexpr std::uint64_t kMaxCasesPerRun = 100'000;  // of one run, one shard, one merge

// Cases with index = index (mod count) of a sweep split in `count` pieces.
struct Shard {
  std::size_t index = 0;
  std::size_t count = 1;
  bool contains(std::size_t case_index) const { return case_index % count == index; }
  // How many of `cases` (indexes 0 .. cases-1) belong to the shard.
  std::uint64_t size_of(std::uint64_t cases) const {
    return cases > index ? (cases - index - 1) / count + 1 : 0;
  }
};
std::string to_string(const Shard& shard);  // "I/N"

// InputError (one line with the numbers, the limit and the shards it needs) when a study of
// `cases` cases exceeds kMaxStudyCases, or its shard more than kMaxCasesPerRun.
void check_sweep_size(std::uint64_t cases, const Shard& shard);

}  // namespace ctol
