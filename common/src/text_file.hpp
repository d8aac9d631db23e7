#pragma once
// Reading an input file as text, bounded: binary data and runaway tokens or lines stop the read
// with an error naming the file and the line, before they exhaust memory.
#include <cstddef>
#include <new>
#include <string>

#include "collide/error.hpp"

namespace collide::detail {

struct TextLimits {
  std::size_t max_token = 0;  ///< longest run of non-whitespace; 0: no bound
  std::size_t max_line = 0;   ///< longest line; 0: no bound
};

/// The whole file. Throws InputError at the first control character other than whitespace (a
/// binary file, /dev/zero) and where a token or a line exceeds its bound.
std::string read_text_file(const std::string& path, TextLimits limits);

/// Runs `read`, turning an allocation failure into a ResourceError naming the file and `stage`
/// (what was being read), once what it allocated is freed.
template <class F>
auto out_of_memory_as_error(const std::string& path, const char* stage, F&& read) {
  try {
    return read();
  } catch (const std::bad_alloc&) {
    throw ResourceError(path + ": out of memory " + stage);
  }
}

/// The file's size in bytes, or 0 where it is no regular file (a pipe, a device).
std::size_t regular_file_size(const std::string& path);

}  // namespace collide::detail
