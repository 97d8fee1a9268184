// The names of an enum's values, from one table per enum: the name of a value, the value of a
// name, and every value in order. A failed look-up lists the known names from the same table, so
// adding a value is one line of the table and no message has to be retyped.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ctol/foundation/errors.hpp"

namespace ctol {

template <class Enum, std::size_t N>
using EnumNames = std::array<std::pair<Enum, const char*>, N>;

// A name that is not one of an enum's values: the name, what it names and the known names are data.
class UnknownNameError : public InputError {
 public:
  UnknownNameError(std::string what, std::string name, std::vector<std::string> known);
  const std::string& kind() const { return kind_; }
  const std::string& name() const { return name_; }
  const std::vector<std::string>& known() const { return known_; }

 private:
  std::string kind_, name_;
  std::vector<std::string> known_;
};

// The name of `value` in `names`; "unknown" for a value the table lacks (the registries' tests
// check that each table holds every value).
template <class Enum, std::size_t N>
constexpr const char* enum_name(const EnumNames<Enum, N>& names, Enum value) {
  for (const auto& [v, name] : names) {
    if (v == value) return name;
  }
  return "unknown";
}

// Every value, in the table's order.
template <class Enum, std::size_t N>
std::vector<Enum> enum_values(const EnumNames<Enum, N>& names) {
  std::vector<Enum> values;
  values.reserve(N);
  for (const auto& entry : names) values.push_back(entry.first);
  return values;
}

// Every name, in the table's order.
template <class Enum, std::size_t N>
std::vector<std::string> enum_name_list(const EnumNames<Enum, N>& names) {
  std::vector<std::string> list;
  list.reserve(N);
  for (const auto& entry : names) list.emplace_back(entry.second);
  return list;
}

// The value named `name`; UnknownNameError ("unknown KIND 'NAME' (known: a, b, c)") otherwise.
template <class Enum, std::size_t N>
Enum enum_from_name(const EnumNames<Enum, N>& names, std::string_view name, std::string kind) {
  for (const auto& [value, value_name] : names) {
    if (name == value_name) return value;
  }
  throw UnknownNameError(std::move(kind), std::string(name), enum_name_list(names));
}

}  // namespace ctol
