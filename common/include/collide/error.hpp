#pragma once
#include <stdexcept>
#include <string>
#include <string_view>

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

/// The machine ran out of memory while reading input: the message names the file and the stage.
/// Not necessarily the input's fault, so the program treats it as any other failure.
struct ResourceError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Input text as an error message echoes it: at most `most` characters, then "...", so that a
/// megabyte of garbage still gives a one-line message.
inline std::string excerpt(std::string_view text, std::size_t most = 40) {
  if (text.size() <= most) return std::string(text);
  // Not in the middle of a UTF-8 sequence.
  while (most > 0 && (static_cast<unsigned char>(text[most]) & 0xC0) == 0x80) --most;
  return std::string(text.substr(0, most)) + "...";
}

}  // namespace collide
