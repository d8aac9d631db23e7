#pragma once
// Per-object axis-aligned boxes for the broad phase.
#include <span>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

struct Aabb {
  Vec3<double> lo, hi;
};

/// Closed boxes: boxes that only touch overlap.
COLLIDE_HD_INLINE bool overlaps(const Aabb& a, const Aabb& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z &&
         b.lo.z <= a.hi.z;
}

enum class BoundsKind {
  Cube,   ///< V-Collide's: a cube around the vertex centroid, half side = the farthest vertex's distance
  Tight,  ///< the box of the transformed vertices, recomputed every frame
};

/// What the cube boxes need of a mesh: the centroid of its vertices and the farthest vertex's distance.
struct MeshSphere {
  Vec3<double> center;
  double radius;
};

MeshSphere bounding_sphere(const Mesh& mesh);

/// Computes each object's box for one frame. Boxes are padded by a few ulps of their coordinates so
/// that rounding in the transform never shrinks a box below the vertices it must contain.
class BoxBuilder {
 public:
  BoxBuilder(const SceneGeometry& geometry, BoundsKind kind);
  void build(std::span<const Pose> poses, std::vector<Aabb>& boxes) const;
  BoundsKind kind() const { return kind_; }

 private:
  const SceneGeometry* geometry_;
  BoundsKind kind_;
  std::vector<MeshSphere> spheres_;
};

}  // namespace collide
