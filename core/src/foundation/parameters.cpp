#include "ctol/foundation/parameters.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "ctol/foundation/input_text.hpp"

namespace ctol {
namespace {

using nlohmann::json;

std::string range_in_words(const ParameterSpec& s) {
  const double big = std::numeric_limits<double>::max();
  if (s.minimum == -big && s.maximum == big) return "";
  if (s.maximum == big) {
    return fmt::format(fmt::runtime(s.minimum_excluded ? " > {:g}" : " >= {:g}"), s.minimum);
  }
  if (s.minimum == -big) return fmt::format(" <= {:g}", s.maximum);
  return fmt::format(fmt::runtime(s.minimum_excluded ? " in ({:g}, {:g}]" : " in [{:g}, {:g}]"),
                     s.minimum, s.maximum);
}

std::string type_in_words(const ParameterSpec& s) {
  switch (s.type) {
    case ParameterType::number:
      return "number" + range_in_words(s);
    case ParameterType::boolean:
      return "boolean";
    case ParameterType::text:
      return s.choices.empty() ? "string" : fmt::format("one of {}", fmt::join(s.choices, ", "));
    case ParameterType::numbers:
      break;
  }
  const std::string length = s.size == 0 ? "" : fmt::format("{} ", s.size);
  return fmt::format("array of {}numbers{}", length, range_in_words(s));
}

json default_json(const ParameterValue& value) {
  return std::visit(
      [](const auto& v) -> json {
        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::monostate>) {
          return nullptr;
        } else {
          return json(v);
        }
      },
      value);
}

void check_number(const json& value, const ParameterSpec& s, const std::string& path) {
  if (!value.is_number()) {
    throw ParameterError(path, fmt::format("must be a number, not {}", json_type_in_words(value)));
  }
  const double x = value.get<double>();
  const bool above = s.minimum_excluded ? x > s.minimum : x >= s.minimum;
  if (!std::isfinite(x) || !above || x > s.maximum) {
    throw ParameterError(
        path, fmt::format("{} is out of range: must be a {}", value.dump(), type_in_words(s)));
  }
}

void check_value(const json& value, const ParameterSpec& s, const std::string& path) {
  switch (s.type) {
    case ParameterType::number:
      check_number(value, s, path);
      return;
    case ParameterType::boolean:
      if (!value.is_boolean()) {
        throw ParameterError(
            path, fmt::format("must be true or false, not {}", json_type_in_words(value)));
      }
      return;
    case ParameterType::text:
      if (!value.is_string()) {
        throw ParameterError(path,
                             fmt::format("must be a string, not {}", json_type_in_words(value)));
      }
      if (!s.choices.empty() && std::find(s.choices.begin(), s.choices.end(),
                                          value.get<std::string>()) == s.choices.end()) {
        throw ParameterError(
            path, fmt::format("unknown value {} (must be {})",
                              quoted_excerpt(value.get<std::string>()), type_in_words(s)));
      }
      return;
    case ParameterType::numbers:
      break;
  }
  if (!value.is_array() || value.empty() || (s.size != 0 && value.size() != s.size)) {
    throw ParameterError(path,
                         fmt::format("must be an {}, not {}", type_in_words(s),
                                     value.is_array() ? fmt::format("array of {}", value.size())
                                                      : json_type_in_words(value)));
  }
  for (std::size_t i = 0; i < value.size(); ++i) {
    check_number(value[i], s, fmt::format("{}[{}]", path, i));
  }
}

}  // namespace

std::string json_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string json_type_in_words(const json& value) {
  switch (value.type()) {
    case json::value_t::null:
      return "null";
    case json::value_t::object:
      return "an object";
    case json::value_t::array:
      return "an array";
    case json::value_t::string:
      return "a string";
    case json::value_t::boolean:
      return "a boolean";
    default:
      break;
  }
  return value.is_number() ? "a number" : "a value of another type";
}

json checked_parameters(const json& given, const ParameterList& list, const std::string& path) {
  if (!given.is_null() && !given.is_object()) {
    throw ParameterError(path.empty() ? "(top level)" : path,
                         fmt::format("must be an object, not {}", json_type_in_words(given)));
  }
  json checked = json::object();
  if (given.is_object()) {
    for (const auto& [key, value] : given.items()) {
      const auto spec = std::find_if(list.begin(), list.end(),
                                     [&](const ParameterSpec& s) { return s.name == key; });
      if (spec == list.end()) {
        std::vector<std::string> known;
        for (const ParameterSpec& s : list) known.push_back(s.name);
        throw ParameterError(json_path(path, key),
                             known.empty()
                                 ? std::string("unknown key (there are no parameters)")
                                 : fmt::format("unknown key (known: {})", fmt::join(known, ", ")));
      }
      check_value(value, *spec, json_path(path, key));
      checked[key] = value;
    }
  }
  for (const ParameterSpec& s : list) {
    if (checked.contains(s.name)) continue;
    if (s.required) throw ParameterError(json_path(path, s.name), "missing");
    checked[s.name] = default_json(s.default_value);
  }
  return checked;
}

std::string describe(const ParameterSpec& s) {
  const json value = default_json(s.default_value);
  const std::string default_text = s.required ? "required" : "default " + value.dump();
  return fmt::format("{}: {}, {} ({})", s.name, type_in_words(s), default_text, s.description);
}

}  // namespace ctol
