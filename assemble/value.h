#pragma once
/// \file A number in a model: a constant, or bound to a named parameter (scaled), so that the
/// continuation engine can vary it. Every element's data is made of these.

#include <array>
#include <string>

namespace shimmy::assemble {

/// A constant, or the value of parameter `parameter` times `scale`.
struct Value {
  double constant = 0.0;
  int parameter = -1;  // index into Model::parameters, -1 for a constant
  double scale = 1.0;  // value = scale * p[parameter]

  [[nodiscard]] static Value of(double v) { return Value{v, -1, 1.0}; }
  template <typename T, typename P>
  [[nodiscard]] T eval(const P& p) const {
    if (parameter < 0) return T(constant);
    return scale * p[parameter];
  }
};
using Value3 = std::array<Value, 3>;

template <typename T, typename P>
[[nodiscard]] std::array<T, 3> eval3(const Value3& v, const P& p) {
  return {v[0].template eval<T>(p), v[1].template eval<T>(p), v[2].template eval<T>(p)};
}

struct Parameter {
  std::string name;
  double value = 0.0;
  std::string unit;
};

}  // namespace shimmy::assemble
