#include "ctol/foundation/input_text.hpp"

#include <charconv>
#include <cmath>
#include <system_error>

#include <fmt/format.h>

namespace ctol {
namespace {

std::string escaped_byte(unsigned char c) {
  if (c == '\\') return "\\\\";
  if (c == '\'') return "\\'";
  if (c >= 0x20 && c <= 0x7e) return std::string(1, static_cast<char>(c));
  return fmt::format("\\x{:02x}", c);
}

std::string escaped_all(std::string_view text) {
  std::string out;
  for (const char c : text) out += escaped_byte(static_cast<unsigned char>(c));
  return out;
}

// The longest prefix (or suffix) of `text` whose escaped form fits in `room` characters.
std::string escaped_prefix(std::string_view text, std::size_t room) {
  std::string out;
  for (const char c : text) {
    const std::string piece = escaped_byte(static_cast<unsigned char>(c));
    if (out.size() + piece.size() > room) break;
    out += piece;
  }
  return out;
}

std::string escaped_suffix(std::string_view text, std::size_t room) {
  std::string out;
  for (auto it = text.rbegin(); it != text.rend(); ++it) {
    const std::string piece = escaped_byte(static_cast<unsigned char>(*it));
    if (out.size() + piece.size() > room) break;
    out.insert(0, piece);
  }
  return out;
}

bool escaped_fits(std::string_view text, std::size_t max_chars) {
  std::size_t length = 0;
  for (const char c : text) {
    length += escaped_byte(static_cast<unsigned char>(c)).size();
    if (length > max_chars) return false;
  }
  return true;
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// Digits from `i` on; returns how many.
std::size_t skip_digits(std::string_view text, std::size_t& i) {
  const std::size_t start = i;
  while (i < text.size() && is_digit(text[i])) ++i;
  return i - start;
}

bool is_decimal_syntax(std::string_view text) {
  std::size_t i = 0;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  std::size_t digits = skip_digits(text, i);
  if (i < text.size() && text[i] == '.') {
    ++i;
    digits += skip_digits(text, i);
  }
  if (digits == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    if (skip_digits(text, i) == 0) return false;
  }
  return i == text.size();
}

}  // namespace

std::string escaped_excerpt(std::string_view text, std::size_t max_chars) {
  if (escaped_fits(text, max_chars)) return escaped_all(text);
  const std::size_t room = max_chars > 3 ? max_chars - 3 : 0;
  const std::size_t head_room = room - room / 3;
  return escaped_prefix(text, head_room) + "..." + escaped_suffix(text, room - head_room);
}

std::string quoted_excerpt(std::string_view text, std::size_t max_chars) {
  if (escaped_fits(text, max_chars)) return fmt::format("'{}'", escaped_all(text));
  return fmt::format("'{}' ({} bytes)", escaped_excerpt(text, max_chars), text.size());
}

std::optional<double> strict_decimal(std::string_view text) {
  const std::size_t first = text.find_first_not_of(" \t");
  if (first == std::string_view::npos) return std::nullopt;
  text = text.substr(first, text.find_last_not_of(" \t") - first + 1);
  if (!is_decimal_syntax(text)) return std::nullopt;
  if (text.front() == '+') text.remove_prefix(1);  // from_chars takes no plus sign
  double value = 0.0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error != std::errc() || end != text.data() + text.size() || !std::isfinite(value)) {
    return std::nullopt;
  }
  return value;
}

}  // namespace ctol
