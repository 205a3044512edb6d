#pragma once
/// \file What an element kind reads from its table in model.toml, without knowing TOML: each
/// kind's `read` takes its own keys through this interface (model_file.cpp implements it),
/// and every key it does not take is refused as unknown, with the nearest known key.

#include "assemble/curve.h"
#include "assemble/value.h"

#include <string>

namespace shimmy::assemble {

class ElementReader {
 public:
  virtual ~ElementReader() = default;
  [[nodiscard]] virtual bool has(const std::string& key) const = 0;
  /// "file:line: table.key", for messages.
  [[nodiscard]] virtual std::string where(const std::string& key) const = 0;
  /// The index of the marker named by `key`.
  virtual int marker(const std::string& key) = 0;
  /// The body a marker is on (-1: ground).
  [[nodiscard]] virtual int body_of(int marker) const = 0;
  /// A number in [lo, hi] or a parameter of unit `unit` (with an optional minus sign).
  virtual Value value(const std::string& key, const std::string& unit, double lo, double hi) = 0;
  virtual Value value_or(const std::string& key, double fallback, const std::string& unit, double lo, double hi) = 0;
  /// Three values of unit `unit`, zero when the key is absent.
  virtual Value3 value3_or_zero(const std::string& key, const std::string& unit) = 0;
  /// A curve table { x = [...], y = [...] }, fitted.
  virtual Curve curve(const std::string& key) = 0;
};

}  // namespace shimmy::assemble
