#pragma once
/// \file A registry of element kinds as a type list. Each kind is a struct with a static
/// `name` (its `type` in model.toml); the model stores the kind's index, and `visit` calls a
/// generic function with the kind's type, so that the templated (AD) residual dispatches to
/// each kind's code without virtual calls. Adding a kind is one new file and its entry in
/// the list (joints/registry.h, forces/registry.h).

#include "io/check.h"

#include <array>
#include <string_view>
#include <type_traits>
#include <utility>

namespace shimmy::assemble {

template <typename... K>
struct Kinds {
  static constexpr int size = static_cast<int>(sizeof...(K));
  static constexpr std::array<std::string_view, sizeof...(K)> names = {K::name...};

  /// The kind called `name`, or -1.
  [[nodiscard]] static constexpr int index(std::string_view name) {
    for (int i = 0; i < size; ++i)
      if (names[static_cast<std::size_t>(i)] == name) return i;
    return -1;
  }
  /// f(std::type_identity<Kind>{}) for the kind with index `kind`.
  template <typename F>
  static void visit(int kind, F&& f) {
    SHIMMY_ASSERT(kind >= 0 && kind < size, "element kind {} of {}", kind, size);
    [&]<std::size_t... I>(std::index_sequence<I...>) {
      (void)((kind == static_cast<int>(I) ? (f(std::type_identity<K>{}), true) : false) || ...);
    }
    (std::index_sequence_for<K...>{});
  }
};

}  // namespace shimmy::assemble
