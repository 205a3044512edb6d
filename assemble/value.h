#pragma once
/// \file A number in a model: a constant, or bound to a named parameter (scaled), so that the
/// continuation engine can vary it. Every element's data is made of these.

#include <array>
#include <limits>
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

/// A named parameter and the values it may take: the range its own `min` and `max` keys
/// give, narrowed by every key bound to it (a damper's scale or a stiffness takes no
/// negative value, so neither does a parameter bound to one). The reasons say which key
/// set each end, for the messages that refuse a value outside.
struct Parameter {
  std::string name;
  double value = 0.0;
  std::string unit;
  double min = -std::numeric_limits<double>::infinity();
  double max = std::numeric_limits<double>::infinity();
  std::string min_reason, max_reason;
};

}  // namespace shimmy::assemble
