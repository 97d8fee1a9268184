#include "ctol/model/equation_slips.hpp"

#include <array>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {
namespace {

struct SlipField {
  const char* name;
  bool EquationSlips::*member;
};

constexpr std::array<SlipField, 5> kSlips = {{{"thrust_13", &EquationSlips::thrust_13},
                                              {"k2_13", &EquationSlips::k2_13},
                                              {"quadratic_14", &EquationSlips::quadratic_14},
                                              {"a42_sign", &EquationSlips::a42_sign},
                                              {"b_24", &EquationSlips::b_24}}};

std::vector<std::string> names_on(const EquationSlips& slips) {
  std::vector<std::string> names;
  for (const SlipField& field : kSlips) {
    if (slips.*field.member) names.emplace_back(field.name);
  }
  return names;
}

}  // namespace

const std::vector<std::string>& equation_slip_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all;
    for (const SlipField& field : kSlips) all.emplace_back(field.name);
    return all;
  }();
  return names;
}

EquationSlips parse_slips(std::string_view list) {
  EquationSlips slips;
  if (list.empty() || list == "none") return slips;
  std::size_t start = 0;
  while (start <= list.size()) {
    const std::size_t comma = std::min(list.find(',', start), list.size());
    const std::string_view name = list.substr(start, comma - start);
    bool found = false;
    for (const SlipField& field : kSlips) {
      if (name != field.name) continue;
      if (slips.*field.member) {
        throw InputError(fmt::format("slip '{}' is given twice in '{}'", name, list));
      }
      slips.*field.member = true;
      found = true;
    }
    if (!found) {
      throw InputError(fmt::format("unknown slip '{}' in '{}' (known: {}, or none)", name, list,
                                   fmt::join(equation_slip_names(), ", ")));
    }
    start = comma + 1;
  }
  return slips;
}

std::string describe(const EquationSlips& slips) {
  const std::vector<std::string> names = names_on(slips);
  return names.empty() ? std::string("none") : fmt::format("{}", fmt::join(names, ","));
}

nlohmann::json to_json(const EquationSlips& slips) {
  return names_on(slips);
}

}  // namespace ctol
