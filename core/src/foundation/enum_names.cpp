#include "ctol/foundation/enum_names.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "ctol/foundation/input_text.hpp"

namespace ctol {

UnknownNameError::UnknownNameError(std::string what, std::string name,
                                   std::vector<std::string> known)
    : InputError(fmt::format("unknown {} {} (known: {})", what, quoted_excerpt(name),
                             fmt::join(known, ", "))),
      kind_(std::move(what)),
      name_(std::move(name)),
      known_(std::move(known)) {}

}  // namespace ctol
