// Text read from a user's file as the readers echo and read it: an excerpt quoted short and
// escaped, so that a message stays one printable line whatever the input holds, and a strict
// decimal number.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace ctol {

// The most characters of an input value a message quotes, and of a file path.
inline constexpr std::size_t kMaxQuotedChars = 60;
inline constexpr std::size_t kMaxQuotedPathChars = 240;

// `text` for one line of a message: printable ASCII as it is, a backslash and a single quote as
// \\ and \', every other byte (control characters, NUL, bytes above 0x7e) as \xNN. A text whose
// escaped form is longer than `max_chars` keeps its beginning and its end with "..." between.
std::string escaped_excerpt(std::string_view text, std::size_t max_chars = kMaxQuotedChars);

// escaped_excerpt in single quotes, followed by the length when it was shortened:
// 'abc', or 'aaaa...zzzz' (100000 bytes).
std::string quoted_excerpt(std::string_view text, std::size_t max_chars = kMaxQuotedChars);

// The number `text` spells, when all of it (spaces and tabs around it aside) is one decimal
// number: an optional sign, digits with an optional decimal point, an optional exponent, finite
// in double precision. Hexadecimal, inf, nan, an empty text, anything after the number and a
// value beyond the range of a double give nullopt.
std::optional<double> strict_decimal(std::string_view text);

}  // namespace ctol
