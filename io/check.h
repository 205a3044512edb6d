#pragma once
/// \file Programming errors (a broken precondition of shimmy's own code, not bad input):
/// named by file, line and condition, as their own exception type, so that a stage reports
/// them as internal errors (a bug to report) and a test can tell them from refused input.
///
///   SHIMMY_CHECK(cond, "format", args...)   always on: cheap checks at library boundaries
///   SHIMMY_ASSERT(cond, "format", args...)  debug and test builds only (off with NDEBUG)
///   SHIMMY_FAIL("format", args...)          a branch that must not be reached

#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace shimmy {

class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] inline void internal_error(const char* file, int line, const char* condition, const std::string& message) {
  throw InternalError(fmt::format("{}:{}: {} (broken: {})", file, line, message, condition));
}

}  // namespace shimmy

#define SHIMMY_CHECK(condition, ...) \
  ((condition) ? void(0) : ::shimmy::internal_error(__FILE__, __LINE__, #condition, fmt::format(__VA_ARGS__)))

#define SHIMMY_FAIL(...) ::shimmy::internal_error(__FILE__, __LINE__, "unreachable", fmt::format(__VA_ARGS__))

#ifndef NDEBUG
#define SHIMMY_ASSERT(condition, ...) SHIMMY_CHECK(condition, __VA_ARGS__)
#else
#define SHIMMY_ASSERT(condition, ...) ((void)0)
#endif
