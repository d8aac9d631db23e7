#pragma once
// Per-object axis-aligned boxes for the broad phase.
#include <cmath>
#include <cstddef>
#include <span>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

// 16-byte aligned, so that a GPU kernel moves a box in three 16-byte loads instead of six: the
// sweep's gather into sorted order and its walk are bound by how many loads are in flight.
struct alignas(16) Aabb {
  Vec3<double> lo, hi;
};
static_assert(sizeof(Aabb) == 48, "six doubles, no padding");

/// Closed boxes: boxes that only touch overlap.
COLLIDE_HD_INLINE bool overlaps(const Aabb& a, const Aabb& b) {
  return a.lo.x <= b.hi.x && b.lo.x <= a.hi.x && a.lo.y <= b.hi.y && b.lo.y <= a.hi.y && a.lo.z <= b.hi.z &&
         b.lo.z <= a.hi.z;
}

/// The axis along which box centres spread most, from per-axis sums of the centres and of their
/// squares over n boxes: sweeping along it separates the most pairs early. CPU and GPU sweeps share it.
COLLIDE_HD_INLINE int axis_of_largest_spread(const double* sum, const double* sum_of_squares, double n) {
  int best = 0;
  double best_variance = -1;
  for (int k = 0; k < 3; ++k) {
    const double mean = sum[k] / n, variance = sum_of_squares[k] / n - mean * mean;
    if (variance > best_variance) {
      best_variance = variance;
      best = k;
    }
  }
  return best;
}

/// What one frame's boxes span, reduced over every box.
struct FrameExtent {
  double lo[3], hi[3];       ///< smallest minimum and largest maximum per axis
  double extent[3];          ///< largest box size per axis
  double sum[3], sum_sq[3];  ///< of the box centres, for the axis of largest spread
};

/// The axis of largest spread of the n boxes an extent was reduced from (n = 0 counts as 1).
COLLIDE_HD_INLINE int axis_of_largest_spread(const FrameExtent& e, std::size_t n) {
  return axis_of_largest_spread(e.sum, e.sum_sq, double(n > 0 ? n : 1));
}

/// The extent of boxes[0, n) (the GPU's sweeps reduce the same on the device).
inline FrameExtent frame_extent(const Aabb* boxes, std::size_t n) {
  FrameExtent e{};
  for (int k = 0; k < 3; ++k) {
    e.lo[k] = n ? boxes[0].lo[k] : 0;
    e.hi[k] = n ? boxes[0].hi[k] : 0;
  }
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      const Aabb& b = boxes[i];
      e.lo[k] = b.lo[k] < e.lo[k] ? b.lo[k] : e.lo[k];
      e.hi[k] = b.hi[k] > e.hi[k] ? b.hi[k] : e.hi[k];
      const double size = b.hi[k] - b.lo[k], centre = 0.5 * (b.lo[k] + b.hi[k]);
      e.extent[k] = size > e.extent[k] ? size : e.extent[k];
      e.sum[k] += centre;
      e.sum_sq[k] += centre * centre;
    }
  return e;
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

/// Each mesh's largest absolute vertex coordinate: the radius the error bounds take
/// (collide/error_bound.hpp).
std::vector<double> mesh_radii(const std::vector<Mesh>& meshes);

/// Pads a box by a few ulps of its coordinates, so that rounding in the transform never shrinks it
/// below the vertices it must contain.
COLLIDE_HD_INLINE Aabb padded(Aabb box) {
  const double magnitude = fmax(max_abs(box.lo), max_abs(box.hi));
  const double pad = 4 * 0x1p-52 * magnitude;  // 4 double epsilons
  box.lo = box.lo - Vec3<double>{pad, pad, pad};
  box.hi = box.hi + Vec3<double>{pad, pad, pad};
  return box;
}

/// V-Collide's cube: the largest singular value (`stretch`) bounds how far any vertex can land from
/// the mapped centroid. Host and device compute it with the same code, so their boxes are identical.
COLLIDE_HD_INLINE Aabb cube_box(const Affine<double>& pose, double stretch, const MeshSphere& sphere) {
  const Vec3<double> c = pose.apply(sphere.center);
  const double r = sphere.radius * stretch;
  return padded({c - Vec3<double>{r, r, r}, c + Vec3<double>{r, r, r}});
}

/// The box of a mesh's vertices under a pose.
COLLIDE_HD_INLINE Aabb tight_box(const Affine<double>& pose, const Triangle<double>* triangles, std::size_t count) {
  Aabb box{pose.apply(triangles[0].v[0]), pose.apply(triangles[0].v[0])};
  for (std::size_t t = 0; t < count; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3<double> w = pose.apply(triangles[t].v[k]);
      box.lo = {fmin(box.lo.x, w.x), fmin(box.lo.y, w.y), fmin(box.lo.z, w.z)};
      box.hi = {fmax(box.hi.x, w.x), fmax(box.hi.y, w.y), fmax(box.hi.z, w.z)};
    }
  return padded(box);
}

/// Computes each object's box for one frame on the host.
class BoxBuilder {
 public:
  BoxBuilder(const SceneGeometry& geometry, BoundsKind kind);
  void build(std::span<const Pose> poses, std::vector<Aabb>& boxes) const;
  /// One object's box (the same as build's).
  Aabb box_of(std::size_t object, const Pose& pose) const;
  BoundsKind kind() const { return kind_; }

 private:
  const SceneGeometry* geometry_;
  BoundsKind kind_;
  std::vector<MeshSphere> spheres_;
};

}  // namespace collide
