#pragma once
// When an analytic capsule (the points within a radius of a segment) meets a capsule, a sphere, a
// box or a triangle mesh: their surfaces meet. For two solids that is: they overlap (the segments
// nearer than the radii's sum, the segment within the radius of the box) and neither lies strictly
// inside the other. Containment needs only corners and ends: a point's distance to a segment is
// convex, so its largest over a segment, a box or a triangle is at an end, a corner or a vertex.
// A sphere is a capsule of zero length. In double: rounding may flip pairs within it of touching.
#include <algorithm>
#include <cmath>

#include "collide/exact.hpp"
#include "collide/segment_distance.hpp"
#include "strategies/narrow/spheres/box_contact.hpp"
#include "strategies/narrow/spheres/capsule_rule.hpp"

namespace collide {

/// An analytic capsule or sphere under a similarity pose.
inline WorldCapsule world_capsule(const AnalyticShape& shape, const Pose& pose) {
  const Vec3<double> axis{0, shape.kind == AnalyticShape::Kind::Capsule ? shape.half_length : 0.0, 0};
  return {pose.affine.apply(shape.center - axis), pose.affine.apply(shape.center + axis), pose.scale * shape.radius};
}

/// The least squared distance from segment [p0, p1] to the solid box of half extents `half` about
/// the origin, in the box's frame: 0 where the segment enters the box, else the least of its ends'
/// distances to the box and its distances to the box's 12 edges.
inline double segment_box_distance2(Vec3<double> p0, Vec3<double> p1, Vec3<double> half) {
  double enter = 0, leave = 1;  // the segment's part within the slabs so far
  bool enters = true;
  for (int k = 0; k < 3 && enters; ++k) {
    const double d = p1[k] - p0[k];
    if (d == 0) {
      enters = std::fabs(p0[k]) <= half[k];
      continue;
    }
    double t0 = (-half[k] - p0[k]) / d, t1 = (half[k] - p0[k]) / d;
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    leave = std::min(leave, t1);
    enters = enter <= leave;
  }
  if (enters) return 0;
  const auto point_box = [&](Vec3<double> p) {
    double sum = 0;
    for (int k = 0; k < 3; ++k) {
      const double out = std::max(std::fabs(p[k]) - half[k], 0.0);
      sum += out * out;
    }
    return sum;
  };
  double best = std::min(point_box(p0), point_box(p1));
  for (int k = 0; k < 3; ++k) {
    const int u = (k + 1) % 3, w = (k + 2) % 3;
    for (int corner = 0; corner < 4; ++corner) {
      Vec3<double> lo{0, 0, 0};
      lo[u] = corner & 1 ? half[u] : -half[u];
      lo[w] = corner & 2 ? half[w] : -half[w];
      Vec3<double> hi = lo;
      lo[k] = -half[k];
      hi[k] = half[k];
      best = std::min(best, segment_segment_distance2(p0, p1, lo, hi));
    }
  }
  return best;
}

/// A capsule and a box: the box within the radius of the segment, the capsule not strictly inside
/// the box (each end's ball clear of every face) and the box not strictly inside the capsule (every
/// corner nearer the segment than the radius).
inline bool capsule_meets_box_double(const WorldCapsule& c, const WorldBox& b) {
  const Vec3<double> p0 = in_box_frame(b, c.a), p1 = in_box_frame(b, c.b);
  if (!(segment_box_distance2(p0, p1, b.half) <= c.radius * c.radius)) return false;
  bool capsule_inside = true;
  for (int k = 0; k < 3; ++k)
    capsule_inside = capsule_inside && std::fabs(p0[k]) + c.radius < b.half[k] &&
                     std::fabs(p1[k]) + c.radius < b.half[k];
  if (capsule_inside) return false;
  for (int k = 0; k < 8; ++k)
    if (!(point_segment_distance2(box_corner(b, k), c.a, c.b) < c.radius * c.radius)) return true;
  return false;  // every corner strictly inside
}

/// Whether a capsule's surface meets triangle t: some point of the triangle within the radius of the
/// segment and some point not nearer than it (a vertex, the farthest point being one).
inline bool capsule_meets_triangle_double(const WorldCapsule& c, const Triangle<double>& t) {
  const double r2 = c.radius * c.radius;
  if (!(segment_triangle_distance2(c.a, c.b, t) <= r2)) return false;
  for (const Vec3<double>& v : t.v)
    if (point_segment_distance2(v, c.a, c.b) >= r2) return true;
  return false;  // the triangle strictly inside the capsule
}

/// The box about segment [a, b] grown by `pad` on every side: a triangle whose own box is apart
/// from it is farther than `pad` from the segment, so no test of its own is needed.
struct SegmentBox {
  Vec3<double> lo, hi;
  SegmentBox(Vec3<double> a, Vec3<double> b, double pad) {
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(a[k], b[k]) - pad;
      hi[k] = std::max(a[k], b[k]) + pad;
    }
  }
  bool apart(const Triangle<double>& t) const {
    for (int k = 0; k < 3; ++k)
      if (std::max({t.v[0][k], t.v[1][k], t.v[2][k]}) < lo[k] || std::min({t.v[0][k], t.v[1][k], t.v[2][k]}) > hi[k])
        return true;
    return false;
  }
};

/// Double: a capsule in a mesh's model frame against one of the mesh's triangles, after the test
/// of its box against `box` (the capsule's, SegmentBox(c.a, c.b, c.radius)); `tested` counts the
/// triangles tested in full. The loop over a mesh and the walk of its tree (capsule_tree.hpp)
/// decide each triangle by it.
inline bool capsule_meets_mesh_triangle_double(const WorldCapsule& c, const SegmentBox& box, const Triangle<double>& t,
                                               uint64_t& tested) {
  if (box.apart(t)) return false;
  ++tested;
  return capsule_meets_triangle_double(c, t);
}

/// A capsule, given in a mesh's model frame, against every triangle of the mesh: whether its
/// surface meets one. The reference the tree walk is held to.
inline bool capsule_meets_mesh_double(const WorldCapsule& c, const Mesh& mesh, uint64_t& tested) {
  const SegmentBox box(c.a, c.b, c.radius);
  for (const Triangle<double>& t : mesh)
    if (capsule_meets_mesh_triangle_double(c, box, t, tested)) return true;
  return false;
}

/// Filtered and exact: the box about a world capsule, widened by far more than the boxes' rounding.
inline SegmentBox exact_capsule_box(const WorldCapsule& c) {
  return {c.a, c.b, c.radius + 1e-12 * (max_abs(c.a) + max_abs(c.b) + c.radius)};
}

/// Filtered and exact: a world capsule against a mesh triangle moved into world coordinates in
/// double, as the oracle moves it, in exact rationals, after the test of its box against `box`
/// (exact_capsule_box); `tested` counts the triangles tested in full.
inline bool capsule_meets_mesh_triangle_exactly(const WorldCapsule& c, const SegmentBox& box,
                                                const Affine<double>& pose, const Triangle<double>& model,
                                                uint64_t& tested) {
  const Triangle<double> t = pose.apply(model);
  if (box.apart(t)) return false;
  ++tested;
  return exact_capsule_meets_triangle(c.a, c.b, c.radius, t);
}

/// A world capsule against every triangle of a mesh under `pose`, in exact rationals.
inline bool capsule_meets_mesh_exactly(const WorldCapsule& c, const Mesh& mesh, const Affine<double>& pose,
                                       uint64_t& tested) {
  const SegmentBox box = exact_capsule_box(c);
  for (const Triangle<double>& t : mesh)
    if (capsule_meets_mesh_triangle_exactly(c, box, pose, t, tested)) return true;
  return false;
}

/// A capsule in world coordinates moved into the model frame of an object under a similarity pose
/// (p_model = L^T (p - t) / s^2, L = s R).
inline WorldCapsule capsule_in_model_frame(const WorldCapsule& c, const Pose& pose) {
  const double s = pose.scale;
  const auto to_model = [&](Vec3<double> p) {
    return (1.0 / (s * s)) * transpose_mul(pose.affine.linear, p - pose.affine.translation);
  };
  return {to_model(c.a), to_model(c.b), c.radius / s};
}

}  // namespace collide
