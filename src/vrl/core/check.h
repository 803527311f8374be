#pragma once
// Internal invariants abort; bad user input throws vrl::core::InputError.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace vrl::core {

/// Thrown for bad user input (config, files, arguments). The message names the problem.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

[[noreturn]] inline void abort_invariant(const char* cond, const char* file, int line) {
  std::fprintf(stderr, "vrl: internal invariant failed: %s (%s:%d)\n", cond, file, line);
  std::abort();
}

}  // namespace vrl::core

/// Aborts when an internal invariant does not hold. Never use it for user input.
#define VRL_CHECK(cond) \
  ((cond) ? static_cast<void>(0) : ::vrl::core::abort_invariant(#cond, __FILE__, __LINE__))
