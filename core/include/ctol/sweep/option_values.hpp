// Readers of the values the suite's options take: a count, a shard, a list of names. Each
// refuses what is not exactly such a value with an InputError of one line.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ctol/sweep/shard.hpp"

namespace ctol {

// The one reader of every count the suite is given (--samples, --grid, --shard, --seed, a case
// index, ...): decimal digits only (no sign, space or exponent), the value in [low, high], never
// wrapped around. Anything else is InputError, one line: "<what> '<text>': <why>" (without
// "<what> " when `what` is empty).
std::uint64_t parse_count(std::string_view text, std::uint64_t low, std::uint64_t high,
                          std::string_view what);

// "I/N" with 0 <= I < N <= kMaxStudyCases; anything else is InputError with one line saying
// what is wrong.
Shard parse_shard(std::string_view text);

// The one reader of every comma-separated list of names the suite is given (--methods,
// --scenarios): one name or more, each non-empty and listed once, in the order given. Anything
// else (a leading, trailing or double comma, a name twice) is InputError, one line:
// "<what> '<text>': <why>" (without "<what> " when `what` is empty); an empty list is
// "<what>: the list is empty".
std::vector<std::string> parse_name_list(std::string_view text, std::string_view what);

// What a command-line validator of a count says: empty when `text` is a count in [low, high]
// (parse_count), else why it is not, in one line.
std::string count_problem(std::string_view text, std::uint64_t low, std::uint64_t high);

// The command line as strings, with "--shard V" joined into "--shard=V", so that a value such as
// -1/2 reaches the shard check instead of being read as an option.
std::vector<std::string> joined_shard_arguments(int argc, char** argv);

}  // namespace ctol
