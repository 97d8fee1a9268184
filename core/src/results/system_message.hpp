// Private to the io layer: the text of an errno value, for error messages.
#pragma once

#include <string>
#include <system_error>

namespace ctol {

inline std::string system_message(int error) {
  return std::error_code(error, std::generic_category()).message();
}

}  // namespace ctol
