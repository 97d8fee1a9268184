// JSON <-> Python objects and NumPy arrays of the core's vectors.
#include <cstring>

#include "bindings.hpp"
#include "ctol/foundation/errors.hpp"

namespace ctol::python {

py::object to_python(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
    case nlohmann::json::value_t::discarded:
      return py::none();
    case nlohmann::json::value_t::boolean:
      return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer:
      return py::int_(value.get<long long>());
    case nlohmann::json::value_t::number_unsigned:
      return py::int_(value.get<unsigned long long>());
    case nlohmann::json::value_t::number_float:
      return py::float_(value.get<double>());
    case nlohmann::json::value_t::string:
      return py::str(value.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const nlohmann::json& item : value) list.append(to_python(item));
      return list;
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, item] : value.items()) dict[py::str(key)] = to_python(item);
      return dict;
    }
    case nlohmann::json::value_t::binary:
      break;
  }
  throw InputError("a JSON value of binary type has no Python value");
}

nlohmann::json json_of(py::handle value, const std::string& what) {
  if (value.is_none()) return nullptr;
  if (py::isinstance<py::bool_>(value)) return value.cast<bool>();
  if (py::isinstance<py::int_>(value)) return value.cast<long long>();
  if (py::isinstance<py::float_>(value)) return value.cast<double>();
  if (py::isinstance<py::str>(value)) return value.cast<std::string>();
  if (py::isinstance<py::dict>(value)) {
    nlohmann::json object = nlohmann::json::object();
    for (const auto& [key, item] : value.cast<py::dict>()) {
      if (!py::isinstance<py::str>(key)) {
        throw InputError(what + ": a key that is not a string (" +
                         py::str(key).cast<std::string>() + ")");
      }
      const std::string name = key.cast<std::string>();
      object[name] = json_of(item, what + "." + name);
    }
    return object;
  }
  if (py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
    nlohmann::json array = nlohmann::json::array();
    std::size_t i = 0;
    for (const py::handle item : value) {
      array.push_back(json_of(item, what + "[" + std::to_string(i++) + "]"));
    }
    return array;
  }
  if (py::isinstance<py::array>(value) || py::hasattr(value, "tolist")) {  // NumPy
    return json_of(value.attr("tolist")(), what);
  }
  throw InputError(what + ": a " +
                   py::str(py::type::handle_of(value).attr("__name__")).cast<std::string>() +
                   " has no JSON value (numbers, strings, lists and dicts have)");
}

py::array_t<double> array_of(const double* values, py::ssize_t size) {
  py::array_t<double> array(size);
  if (size > 0)
    std::memcpy(array.mutable_data(), values, static_cast<std::size_t>(size) * sizeof(double));
  return array;
}

py::array_t<double> array_of(const std::vector<double>& values) {
  return array_of(values.data(), static_cast<py::ssize_t>(values.size()));
}

py::array_t<double, py::array::c_style | py::array::forcecast> doubles_of(py::handle value) {
  auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!array) throw py::type_error("expected numbers (a float, a sequence or a NumPy array)");
  return array;
}

}  // namespace ctol::python
