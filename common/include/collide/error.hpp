#pragma once
#include <stdexcept>
#include <string>

namespace collide {

/// Bad input: the message is one line naming the file, the line or object or frame, and what
/// was wrong. The command-line program prints it and exits non-zero.
struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A strategy asked to do what it cannot (a pose class, a precision); same treatment as bad input.
struct UnsupportedError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace collide
