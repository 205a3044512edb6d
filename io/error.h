#pragma once
/// \file Error tiers shared by every stage (see STYLE.md): a bug is an `assert`; bad input
/// or configuration is an `InputError` that says where it was found and what was expected;
/// a numerical failure is a `NumericalError` carrying a summary the caller can act on; an
/// output that cannot be written is an `OutputError` naming the path.

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace shimmy {

/// Bad input or configuration (file, line, key, part, node, ...), found up front.
/// Stages map it to exit code 1 and print the message as is.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A numerical method did not succeed (singular matrix, no convergence, ...).
class NumericalError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output could not be written (full disk, no permission): names the path. Stages map
/// it to exit code 1; the atomic writers leave no partial file behind.
class OutputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Builds an InputError from a fmt format string.
template <typename... Args>
[[nodiscard]] InputError input_error(fmt::format_string<Args...> format, Args&&... args) {
  return InputError(fmt::format(format, std::forward<Args>(args)...));
}

/// Builds a NumericalError from a fmt format string.
template <typename... Args>
[[nodiscard]] NumericalError numerical_error(fmt::format_string<Args...> format, Args&&... args) {
  return NumericalError(fmt::format(format, std::forward<Args>(args)...));
}

}  // namespace shimmy
