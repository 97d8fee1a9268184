#include "ctol/sweep/sweep_study.hpp"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

namespace ctol {

namespace {

std::string fnv1a64(const std::string& text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const unsigned char c : text) {
    hash ^= c;
    hash *= 0x100000001b3ULL;
  }
  return fmt::format("{:016x}", hash);
}

}  // namespace

std::string fingerprint(const SweepStudy& study) {
  return fnv1a64(study.name() + "\n" + study.settings().dump());
}

std::string fingerprint(const SweepStudy& study, const Shard& shard) {
  return fnv1a64(fingerprint(study) + "\n" + to_string(shard));
}

}  // namespace ctol
