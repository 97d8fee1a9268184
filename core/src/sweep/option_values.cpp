#include "ctol/sweep/option_values.hpp"

#include <algorithm>
#include <charconv>
#include <string>

#include <fmt/format.h>

#include "ctol/foundation/errors.hpp"

namespace ctol {

std::uint64_t parse_count(std::string_view text, std::uint64_t low, std::uint64_t high,
                          std::string_view what) {
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{}{}'{}': {}", what, what.empty() ? "" : " ", text, why));
  };
  const std::string range = fmt::format("an integer from {} to {}", low, high);
  if (text.empty() || text.find_first_not_of("0123456789") != std::string_view::npos) {
    throw fail(fmt::format("not {}", range));
  }
  std::uint64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error == std::errc::result_out_of_range || (error == std::errc() && value > high)) {
    throw fail(fmt::format("too large: must be {}", range));
  }
  if (error != std::errc() || end != text.data() + text.size()) {
    throw fail(fmt::format("not {}", range));
  }
  if (value < low) throw fail(fmt::format("too small: must be {}", range));
  return value;
}

Shard parse_shard(std::string_view text) {
  const auto slash = text.find('/');
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("--shard '{}': {} (expected I/N with 0 <= I < N)", text, why));
  };
  if (slash == std::string_view::npos) throw fail("no '/'");
  std::uint64_t index = 0, count = 0;
  try {
    index = parse_count(text.substr(0, slash), 0, kMaxStudyCases - 1, "I");
    count = parse_count(text.substr(slash + 1), 1, kMaxStudyCases, "N");
  } catch (const InputError& e) {
    throw fail(e.what());
  }
  if (index >= count) throw fail("I must lie in [0, N)");
  return {static_cast<std::size_t>(index), static_cast<std::size_t>(count)};
}

std::vector<std::string> parse_name_list(std::string_view text, std::string_view what) {
  const auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{}{}'{}': {}", what, what.empty() ? "" : " ", text, why));
  };
  if (text.empty()) {
    throw InputError(fmt::format("{}{}the list is empty", what, what.empty() ? "" : ": "));
  }
  std::vector<std::string> names;
  for (std::size_t start = 0;;) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string name(text.substr(start, comma - start));
    if (name.empty()) {
      throw fail(start == 0             ? "an empty name before the first comma"
                 : comma == text.size() ? "an empty name after the last comma"
                                        : "an empty name between two commas");
    }
    if (std::find(names.begin(), names.end(), name) != names.end()) {
      throw fail(fmt::format("'{}' is listed twice", name));
    }
    names.push_back(name);
    if (comma == text.size()) return names;
    start = comma + 1;
  }
}

std::string count_problem(std::string_view text, std::uint64_t low, std::uint64_t high) {
  try {
    parse_count(text, low, high, "");
    return {};
  } catch (const InputError& e) {
    return e.what();
  }
}

std::vector<std::string> joined_shard_arguments(int argc, char** argv) {
  std::vector<std::string> args;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--shard" && i + 1 < argc) {
      args.push_back(a + "=" + argv[++i]);
    } else {
      args.push_back(a);
    }
  }
  return args;
}

}  // namespace ctol
