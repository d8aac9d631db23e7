#pragma once
// When an analytic capsule (the points within a radius of a segment) meets a capsule, a sphere, a
// box or a triangle mesh: their surfaces meet. For two solids that is: they overlap (the segments
// nearer than the radii's sum, the segment within the radius of the box) and neither lies strictly
// inside the other. Containment needs only corners and ends: a point's distance to a segment is
// convex, so its largest over a segment, a box or a triangle is at an end, a corner or a vertex.
// A sphere is a capsule of zero length. In double: rounding may flip pairs within it of touching.
#include <algorithm>
#include <cmath>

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

/// A capsule, given in a mesh's model frame, against the mesh's triangles: the first that its
/// surface meets, after a box test on each; `tested` counts the triangles tested in full.
inline bool capsule_meets_mesh_double(const WorldCapsule& c, const Mesh& mesh, uint64_t& tested) {
  Vec3<double> lo, hi;
  for (int k = 0; k < 3; ++k) {
    lo[k] = std::min(c.a[k], c.b[k]) - c.radius;
    hi[k] = std::max(c.a[k], c.b[k]) + c.radius;
  }
  for (const Triangle<double>& t : mesh) {
    bool apart = false;
    for (int k = 0; k < 3 && !apart; ++k)
      apart = std::max({t.v[0][k], t.v[1][k], t.v[2][k]}) < lo[k] ||
              std::min({t.v[0][k], t.v[1][k], t.v[2][k]}) > hi[k];
    if (apart) continue;
    ++tested;
    if (capsule_meets_triangle_double(c, t)) return true;
  }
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
