#pragma once
// Wall-clock intervals on the host, for the phases' and the harness's timings.
#include <chrono>

namespace collide {

inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace collide
