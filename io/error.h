#pragma once
/// \file Error tiers shared by every stage (see STYLE.md): a bug is a SHIMMY_CHECK or
/// SHIMMY_ASSERT (io/check.h, InternalError); bad input or configuration is an
/// `InputError` that says where it was found and what was expected; a numerical failure is
/// a `NumericalError`, and where the caller can act on its figures a `NoConvergence`
/// (iterations, residual) or a `Singular` (which matrix, which pivot); an output that
/// cannot be written is an `OutputError` naming the path.

#include <fmt/format.h>

#include <stdexcept>
#include <string>
#include <utility>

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

/// An iteration (Newton, Lanczos, Arnoldi) stopped without converging, and how far it got:
/// the code that catches it can retry, step back or report the figures.
class NoConvergence : public NumericalError {
 public:
  NoConvergence(const std::string& message, int iterations_done, double residual_left)
      : NumericalError(message), iterations(iterations_done), residual(residual_left) {}
  int iterations;   ///< iterations (or converged pairs) done
  double residual;  ///< the residual (scaled as the message says) when it stopped; NaN if none
};

/// A matrix that had to be factored or inverted is singular: which one, and where (a
/// column or pivot, -1 when the factorisation does not say).
class Singular : public NumericalError {
 public:
  Singular(const std::string& message, std::string matrix_name, long pivot = -1)
      : NumericalError(message), matrix(std::move(matrix_name)), index(pivot) {}
  std::string matrix;
  long index;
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
