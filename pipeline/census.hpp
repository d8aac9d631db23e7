#pragma once
// The census of a scene's narrow-phase work: each frame's candidates (any broad phase's) walked
// as the all-triangles strategies walk them (collide/leaf_test.hpp), every count kept. The GPU
// layouts of gpu-all-triangles are chosen on such figures (rows a pair keeps past the first mesh's
// box, full tests up to its first contact), which the kernels cannot count without changing what
// they time.
#include <cstdint>
#include <span>
#include <vector>

#include "collide/leaf_test.hpp"
#include "collide/precision.hpp"
#include "collide/scene.hpp"

namespace collide {

struct WalkCensus {
  std::size_t frames = 0;
  std::size_t candidates = 0;
  std::size_t colliding = 0;  ///< candidates whose walk found a contact
  LeafCensus sums;            ///< over every candidate of every frame
  /// The most box and full tests one candidate's walk made: the slowest pair, against the mean.
  uint64_t max_walk_tests = 0;
  double mean_walk_tests() const {
    return candidates ? double(sums.walk_box_tests + sums.walk_full_tests) / double(candidates) : 0;
  }
};

/// Adds one frame's candidates of `geometry` at `poses` to `census`, walked in T (float or double;
/// a's model frame, no slack: gpu-all-triangles' float and double).
void add_frame_census(const SceneGeometry& geometry, std::span<const Pose> poses, std::span<const Pair> candidates,
                      Precision precision, TriTest test, WalkCensus& census);

}  // namespace collide
