#pragma once
// What every fuzz target shares. The readers take a path (they name it in their errors and resolve
// relative names from its folder), so each input goes through a file of the process's own. A reader
// may refuse an input only with InputError or UnsupportedError, its one-line error; anything else
// that escapes (another exception, a crash, a sanitizer report, an allocation past libFuzzer's
// -malloc_limit_mb) is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "collide/error.hpp"

namespace collide::fuzz {

/// The process's input file: in /dev/shm where it exists, so that millions of inputs cost no disk.
inline const std::string& input_path(const char* suffix) {
  static const std::string path = [suffix] {
    const char* dir = std::getenv("COLLIDE_FUZZ_TMP");
    if (!dir) dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    return std::string(dir) + "/collide-fuzz-" + std::to_string(getpid()) + suffix;
  }();
  static const bool removed_at_exit = std::atexit([] { std::remove(path.c_str()); }) == 0;
  (void)removed_at_exit;
  return path;
}

inline void write_input(const std::string& path, const uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();  // no input file: nothing this run finds would mean anything
  if (size && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
}

/// Runs `read` on the input as a file; the readers' own errors are the expected refusals.
template <typename Read>
void read_input(const uint8_t* data, std::size_t size, const char* suffix, Read&& read) {
  const std::string& path = input_path(suffix);
  write_input(path, data, size);
  try {
    read(path);
  } catch (const InputError&) {
  } catch (const UnsupportedError&) {
  }
}

}  // namespace collide::fuzz
