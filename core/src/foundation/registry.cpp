#include "ctol/foundation/registry.hpp"

#include <fmt/format.h>

namespace ctol::detail {

std::string join_names(const std::vector<std::string>& names) {
  return names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ", "));
}

}  // namespace ctol::detail
