// Forward-mode dual numbers: value + one directional derivative, nestable (Dual<Dual<double>>
// carries second derivatives). Exact derivatives of the model functions written as templates
// (dynamics.hpp), for controllers that need Lie derivatives, without finite-difference error.
#pragma once

#include <cmath>

namespace ctol {

template <class T>
struct Dual {
  T value{};
  T derivative{};

  Dual() = default;
  Dual(T v) : value(v) {}  // NOLINT: a constant is a dual with zero derivative
  Dual(T v, T d) : value(v), derivative(d) {}
};

template <class T>
Dual<T> operator+(const Dual<T>& a, const Dual<T>& b) {
  return {a.value + b.value, a.derivative + b.derivative};
}
template <class T>
Dual<T> operator-(const Dual<T>& a, const Dual<T>& b) {
  return {a.value - b.value, a.derivative - b.derivative};
}
template <class T>
Dual<T> operator-(const Dual<T>& a) {
  return {-a.value, -a.derivative};
}
template <class T>
Dual<T> operator*(const Dual<T>& a, const Dual<T>& b) {
  return {a.value * b.value, a.derivative * b.value + a.value * b.derivative};
}
template <class T>
Dual<T> operator/(const Dual<T>& a, const Dual<T>& b) {
  const T quotient = a.value / b.value;
  return {quotient, (a.derivative - quotient * b.derivative) / b.value};
}
// Mixed with plain numbers (the model's constants).
template <class T>
Dual<T> operator+(const Dual<T>& a, double b) {
  return {a.value + b, a.derivative};
}
template <class T>
Dual<T> operator+(double a, const Dual<T>& b) {
  return {a + b.value, b.derivative};
}
template <class T>
Dual<T> operator-(const Dual<T>& a, double b) {
  return {a.value - b, a.derivative};
}
template <class T>
Dual<T> operator-(double a, const Dual<T>& b) {
  return {a - b.value, -b.derivative};
}
template <class T>
Dual<T> operator*(const Dual<T>& a, double b) {
  return {a.value * b, a.derivative * b};
}
template <class T>
Dual<T> operator*(double a, const Dual<T>& b) {
  return {a * b.value, a * b.derivative};
}
template <class T>
Dual<T> operator/(const Dual<T>& a, double b) {
  return {a.value / b, a.derivative / b};
}
template <class T>
Dual<T> operator/(double a, const Dual<T>& b) {
  return Dual<T>(a) / b;
}

// The functions eqs (6)-(10) use, found by argument-dependent lookup.
template <class T>
Dual<T> sin(const Dual<T>& a) {
  using std::cos, std::sin;
  return {sin(a.value), cos(a.value) * a.derivative};
}
template <class T>
Dual<T> cos(const Dual<T>& a) {
  using std::cos, std::sin;
  return {cos(a.value), -sin(a.value) * a.derivative};
}
template <class T>
Dual<T> sqrt(const Dual<T>& a) {
  using std::sqrt;
  const T root = sqrt(a.value);
  return {root, a.derivative / (2.0 * root)};
}
template <class T>
Dual<T> hypot(const Dual<T>& a, const Dual<T>& b) {
  using std::hypot;
  const T h = hypot(a.value, b.value);
  return {h, (a.value * a.derivative + b.value * b.derivative) / h};
}
template <class T>
Dual<T> atan2(const Dual<T>& y, const Dual<T>& x) {
  using std::atan2;
  return {atan2(y.value, x.value), (x.value * y.derivative - y.value * x.derivative) /
                                       (x.value * x.value + y.value * y.value)};
}

// The value at the bottom of a (possibly nested) dual, e.g. for checks.
inline double value_of(double x) {
  return x;
}
template <class T>
double value_of(const Dual<T>& x) {
  return value_of(x.value);
}

}  // namespace ctol
