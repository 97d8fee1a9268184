#include "ctol/foundation/registry.hpp"

#include <algorithm>

#include <fmt/format.h>

#include "ctol/foundation/input_text.hpp"

namespace ctol {
namespace detail {

std::string join_names(const std::vector<std::string>& names) {
  return names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "));
}

}  // namespace detail

std::string registered_name_problem(std::string_view name) {
  constexpr std::size_t kMaxLength = 64;
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  const auto rest = [&](char c) {
    return letter(c) || (c >= '0' && c <= '9') || c == '_' || c == '-';
  };
  const bool kept = !name.empty() && name.size() <= kMaxLength && letter(name.front()) &&
                    std::all_of(name.begin() + 1, name.end(), rest);
  if (kept) return {};
  return fmt::format(
      "name {} is not a registered name (1 to {} characters: a letter, then "
      "letters, digits, '_' or '-')",
      quoted_excerpt(name), kMaxLength);
}

}  // namespace ctol
