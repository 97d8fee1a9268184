#include "ctol/sweep/shard.hpp"

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {

void check_sweep_size(std::uint64_t cases, const Shard& shard) {
  if (cases > kMaxStudyCases) {
    throw InputError(
        fmt::format("{} cases, more than a study may have ({})", cases, kMaxStudyCases));
  }
  const std::uint64_t in_shard = shard.size_of(cases);
  if (in_shard > kMaxCasesPerRun) {
    const std::uint64_t shards = (cases + kMaxCasesPerRun - 1) / kMaxCasesPerRun;
    throw InputError(fmt::format(
        "{} cases in shard {}, more than one run holds ({}); run it in at least {} shards "
        "(--shard I/{}, docs/studies.md)",
        in_shard, to_string(shard), kMaxCasesPerRun, shards, shards));
  }
}

std::string to_string(const Shard& shard) {
  return fmt::format("{}/{}", shard.index, shard.count);
}

}  // namespace ctol
