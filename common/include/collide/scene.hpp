#pragma once
// What every strategy sees of a scene: meshes, which mesh each object instances, and poses.
#include <compare>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "collide/vec.hpp"

namespace collide {

using Mesh = std::vector<Triangle<double>>;

/// A pair of object ids in canonical form: i < j, each pair once.
struct Pair {
  uint32_t i, j;
  friend auto operator<=>(const Pair&, const Pair&) = default;
};

COLLIDE_HD_INLINE Pair canonical_pair(uint32_t a, uint32_t b) { return a < b ? Pair{a, b} : Pair{b, a}; }

/// An object's placement for one frame: p_world = affine.apply(p_model).
struct Pose {
  Affine<double> affine;
  bool similarity = true;  ///< linear part is scale * rotation (rigid motion with uniform scale)
  double scale = 1;        ///< the uniform scale, when similarity
  double stretch = 1;      ///< largest singular value of the linear part
};

struct ConvexPolytope;  // collide/convex.hpp

/// What a mesh is exactly, in the mesh's model frame: a sphere or a capsule that its triangles only
/// approximate, or a box (axis-aligned in that frame) or a convex polytope that they tile exactly.
/// Mesh: the triangles are the shape.
struct AnalyticShape {
  enum class Kind : uint8_t { Mesh, Sphere, Box, Capsule, Convex };
  Kind kind = Kind::Mesh;
  Vec3<double> center{0, 0, 0};
  double radius = 0;           ///< Sphere, Capsule
  Vec3<double> half{0, 0, 0};  ///< Box: half extents along the model frame's axes, about `center`
  double half_length = 0;      ///< Capsule: the points within `radius` of center -+ (0, half_length, 0)
  std::shared_ptr<const ConvexPolytope> polytope;  ///< Convex: its mesh's, shared by the copies
};

struct SceneGeometry {
  std::vector<Mesh> meshes;
  std::vector<uint32_t> object_mesh;  ///< mesh id of each object
  std::vector<AnalyticShape> shapes;  ///< parallel to meshes, or empty: every mesh a Mesh
  std::size_t object_count() const { return object_mesh.size(); }
  const Mesh& mesh_of(std::size_t object) const { return meshes[object_mesh[object]]; }
  AnalyticShape shape_of_mesh(std::size_t mesh) const { return mesh < shapes.size() ? shapes[mesh] : AnalyticShape{}; }
};

/// A recorded run: absolute poses per frame, frame after frame.
struct Replay {
  SceneGeometry geometry;
  std::vector<Pose> poses;  ///< frame-major: poses[frame * objects + object]
  std::size_t frame_count() const { return geometry.object_count() ? poses.size() / geometry.object_count() : 0; }
  std::span<const Pose> frame(std::size_t f) const {
    const std::size_t n = geometry.object_count();
    return {poses.data() + f * n, n};
  }
};

}  // namespace collide
