// The parameters of a thing chosen by name (a command, a controller, an integrator): what each
// one is, its type, range and default, and a strict reader of a JSON object of them. Unknown
// keys, wrong types and values out of range are refused with one line naming the JSON path.
#pragma once

#include <cstddef>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "ctol/foundation/errors.hpp"

namespace ctol {

enum class ParameterType {
  number,   // a finite double in [minimum, maximum] (or (minimum, maximum])
  boolean,  // true or false
  text,     // a string, one of `choices` when they are given
  numbers,  // an array of `size` finite doubles, each in the range
};

// No value (std::monostate): the parameter is required when `required`, and otherwise decided by
// the context it is used in (the description says how); the checked object then holds null.
using ParameterValue = std::variant<std::monostate, double, bool, std::string, std::vector<double>>;

struct ParameterSpec {
  std::string name{};
  ParameterType type = ParameterType::number;
  ParameterValue default_value{};
  std::string description{};
  double minimum = -std::numeric_limits<double>::max();
  double maximum = std::numeric_limits<double>::max();
  bool minimum_excluded = false;
  std::size_t size = 0;                // numbers: the array's length (0: any length >= 1)
  std::vector<std::string> choices{};  // text: the values allowed (empty: any)
  bool required = false;
};
using ParameterList = std::vector<ParameterSpec>;

// A value refused at a JSON path ("command.parameters.height_m"): the path is data.
class ParameterError : public InputError {
 public:
  ParameterError(const std::string& path, const std::string& reason)
      : InputError(path + ": " + reason), path_(path), reason_(reason) {}
  const std::string& path() const { return path_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string path_, reason_;
};

// The JSON path of `key` inside `path` ("" is the top level).
std::string json_path(const std::string& path, const std::string& key);

// `given` checked against `list` (it must be an object; null counts as {}), with every default
// filled in. Throws ParameterError naming path.key for an unknown key, a wrong type, a value out
// of range and a missing required value.
nlohmann::json checked_parameters(const nlohmann::json& given, const ParameterList& list,
                                  const std::string& path);

// "height_m: number in [-1e+05, 1e+05], default 250 (NOE peak height, m)", for --list-... output.
std::string describe(const ParameterSpec& spec);

// The JSON type of a value in words ("a string", "an array", ...), for error messages.
std::string json_type_in_words(const nlohmann::json& value);

}  // namespace ctol
