#include "ctol/sweep/case_random.hpp"

#include <cmath>

namespace ctol {

namespace {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

CaseRandom::CaseRandom(std::uint64_t seed, std::uint64_t case_index) {
  // Two rounds of the mixer decorrelate neighbouring seeds and indices.
  std::uint64_t s = seed;
  const std::uint64_t a = splitmix64(s);
  std::uint64_t t = a ^ (case_index * 0xd1342543de82ef95ULL + 0x632be59bd9b4e019ULL);
  state_ = splitmix64(t);
}

std::uint64_t CaseRandom::next() {
  return splitmix64(state_);
}

double CaseRandom::uniform() {
  // (k + 0.5) / 2^53: never 0 or 1, so log(u) is finite.
  return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53;
}

double CaseRandom::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double two_pi = 6.283185307179586476925286766559;
  const double r = std::sqrt(-2.0 * std::log(uniform()));
  const double angle = two_pi * uniform();
  spare_ = r * std::sin(angle);
  has_spare_ = true;
  return r * std::cos(angle);
}

}  // namespace ctol
