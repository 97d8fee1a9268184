// JSON <-> Python objects and NumPy arrays of the core's vectors.
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <fmt/format.h>

#include "bindings.hpp"
#include "ctol/foundation/errors.hpp"
#include "ctol/results/results_io.hpp"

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

namespace {

std::string type_name(py::handle value) {
  return py::str(py::type::handle_of(value).attr("__name__")).cast<std::string>();
}

// The index of the first lone surrogate of a str that has no UTF-8 form.
Py_ssize_t first_surrogate(py::handle text) {
  const Py_ssize_t n = PyUnicode_GetLength(text.ptr());
  for (Py_ssize_t i = 0; i < n; ++i) {
    const Py_UCS4 c = PyUnicode_ReadChar(text.ptr(), i);
    if (c >= 0xD800 && c <= 0xDFFF) return i;
  }
  return n;
}

// An int as a JSON integer: int64, or uint64 above int64's range; InputError beyond both.
nlohmann::json integer_of(py::handle value, const std::string& what) {
  int overflow = 0;
  const long long signed_value = PyLong_AsLongLongAndOverflow(value.ptr(), &overflow);
  if (overflow == 0 && !(signed_value == -1 && PyErr_Occurred())) return signed_value;
  PyErr_Clear();
  if (overflow > 0) {
    const unsigned long long unsigned_value = PyLong_AsUnsignedLongLong(value.ptr());
    if (!PyErr_Occurred()) return unsigned_value;
    PyErr_Clear();
  }
  const auto bits = value.attr("bit_length")().cast<long long>();
  const std::string shown =
      bits <= 128 ? py::str(value).cast<std::string>() : fmt::format("an integer of {} bits", bits);
  throw InputError(fmt::format("{}: {} is out of range: must be in [-2^63, 2^64)", what, shown));
}

nlohmann::json float_of(py::handle value, const std::string& what) {
  const double number = PyFloat_AsDouble(value.ptr());
  if (!std::isfinite(number)) {
    throw InputError(fmt::format("{}: {} is not a finite number (JSON holds finite numbers only)",
                                 what, number));
  }
  return number;
}

// The walk of json_of: the dicts and lists being converted, outermost first (a cycle check;
// their number is the depth).
class JsonWalk {
 public:
  nlohmann::json of(py::handle value, const std::string& what) {
    if (value.is_none()) return nullptr;
    if (PyBool_Check(value.ptr())) return value.ptr() == Py_True;
    if (PyLong_Check(value.ptr())) return integer_of(value, what);
    if (PyFloat_Check(value.ptr())) return float_of(value, what);
    if (PyUnicode_Check(value.ptr())) return utf8_of(value, what, "str");
    const bool is_dict = py::isinstance<py::dict>(value);
    if (is_dict || py::isinstance<py::list>(value) || py::isinstance<py::tuple>(value)) {
      enter(value, what);
      nlohmann::json result = is_dict ? object_of(value, what) : array_of(value, what);
      open_.pop_back();
      return result;
    }
    if (py::isinstance<py::array>(value) || py::hasattr(value, "tolist")) {  // NumPy
      return of(value.attr("tolist")(), what);
    }
    throw InputError(what + ": a " + type_name(value) +
                     " has no JSON value (numbers, strings, lists and dicts have)");
  }

 private:
  void enter(py::handle value, const std::string& what) {
    for (const PyObject* open : open_) {
      if (open == value.ptr()) {
        throw InputError(what + ": contains itself (a dict or list cannot hold itself in JSON)");
      }
    }
    if (open_.size() >= static_cast<std::size_t>(kMaxJsonDepth)) {
      throw InputError(fmt::format(
          "{}: nested deeper than {} levels (the limit of the suite's JSON)", what, kMaxJsonDepth));
    }
    open_.push_back(value.ptr());
  }

  nlohmann::json object_of(py::handle value, const std::string& what) {
    nlohmann::json object = nlohmann::json::object();
    for (const auto& [key, item] : value.cast<py::dict>()) {
      if (!PyUnicode_Check(key.ptr())) {
        throw InputError(what + ": a key that is not a string (" +
                         py::repr(key).cast<std::string>() + ")");
      }
      const std::string name = utf8_of(key, what, "key");
      object[name] = of(item, what + "." + name);
    }
    return object;
  }

  nlohmann::json array_of(py::handle value, const std::string& what) {
    nlohmann::json array = nlohmann::json::array();
    std::size_t i = 0;
    for (const py::handle item : value) {
      array.push_back(of(item, what + "[" + std::to_string(i++) + "]"));
    }
    return array;
  }

  std::vector<const PyObject*> open_;
};

}  // namespace

std::string utf8_of(py::handle text, const std::string& what, const char* kind) {
  Py_ssize_t size = 0;
  const char* bytes = PyUnicode_AsUTF8AndSize(text.ptr(), &size);
  if (bytes) return std::string(bytes, static_cast<std::size_t>(size));
  PyErr_Clear();
  throw InputError(fmt::format(
      "{}: a {} that is not valid Unicode (a lone surrogate at index {}): strings must encode "
      "as UTF-8",
      what, kind, first_surrogate(text)));
}

nlohmann::json json_of(py::handle value, const std::string& what) {
  return JsonWalk().of(value, what);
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
