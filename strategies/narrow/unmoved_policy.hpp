#pragma once
// When a GPU narrow phase looks for unmoved objects (--static, where the candidates stay on the
// device). Comparing every pose with the last frame's reads each twice, a cost of its own on
// scenes where everything moves: a frame that finds fewer than `min_unmoved_share` of the objects
// unmoved stops the watch for `probe_every` frames; then one frame records the poses and the next
// compares again.
#include <cstdint>

namespace collide {

struct UnmovedPolicy {
  double min_unmoved_share = 0.125;
  uint32_t probe_every = 16;
};

}  // namespace collide
