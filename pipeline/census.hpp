#pragma once
// The census of a scene's narrow-phase work: each frame's candidates (any broad phase's) walked
// as the all-triangles strategies walk them (collide/leaf_test.hpp), every count kept. The GPU
// layouts of gpu-all-triangles are chosen on such figures (rows a pair keeps past the first mesh's
// box, full tests up to its first contact), which the kernels cannot count without changing what
// they time.
#include <cstdint>
#include <span>
#include <variant>

#include "collide/precision.hpp"
#include "collide/scene.hpp"
#include "strategies/narrow/all_triangles/leaf_meshes.hpp"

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

/// The census of one scene's frames, walked in float or double (a's model frame, no slack:
/// gpu-all-triangles' float and double), its meshes rounded once.
class CensusWalk {
 public:
  /// Throws UnsupportedError for a precision other than float and double.
  CensusWalk(const SceneGeometry& geometry, Precision precision, TriTest test);
  /// Adds one frame's candidates at `poses`.
  void add_frame(std::span<const Pose> poses, std::span<const Pair> candidates);
  const WalkCensus& census() const { return census_; }

 private:
  const SceneGeometry& geometry_;
  TriTest test_;
  std::variant<LeafMeshes<float>, LeafMeshes<double>> meshes_;
  WalkCensus census_;
};

}  // namespace collide
