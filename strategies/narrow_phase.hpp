#pragma once
// The narrow-phase interface: from candidate pairs to the pairs whose surfaces touch.
#include <cstdint>
#include <span>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

/// Work done since prepare(), for throughput figures.
struct NarrowCounters {
  uint64_t box_tests = 0;
  uint64_t triangle_tests = 0;
};

class NarrowPhase {
 public:
  virtual ~NarrowPhase() = default;
  /// Builds per-mesh data (trees, converted triangles) once; objects instancing a mesh share it.
  virtual void prepare(const SceneGeometry& geometry) = 0;
  /// Replaces `out` with the candidates whose closed surfaces intersect in this frame, in
  /// candidate order. Each pair stops at its first triangle contact.
  virtual void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) = 0;
  virtual NarrowCounters counters() const = 0;
};

}  // namespace collide
