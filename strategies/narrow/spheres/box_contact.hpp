#pragma once
// When an analytic box meets a box or a sphere: their closed solids overlap and neither lies
// strictly inside the other (a shape inside another without surface contact does not collide, as
// for meshes). In double: rounding may flip pairs within it of touching, as the meshes' tests do.
#include <algorithm>
#include <cmath>

#include "collide/scene.hpp"
#include "collide/vec.hpp"

namespace collide {

/// A box in world coordinates: its centre, its unit axes (the columns of `axes`) and its half
/// extents along them.
struct WorldBox {
  Vec3<double> center;
  Mat3<double> axes;
  Vec3<double> half;
};

/// An analytic box under a similarity pose (linear part scale * rotation).
inline WorldBox world_box(const AnalyticShape& box, const Pose& pose) {
  return {pose.affine.apply(box.center), (1.0 / pose.scale) * pose.affine.linear, pose.scale * box.half};
}

/// A point in the box's frame: its coordinates along the box's axes, from the box's centre.
inline Vec3<double> in_box_frame(const WorldBox& b, Vec3<double> p) { return transpose(b.axes) * (p - b.center); }

inline bool strictly_inside(const WorldBox& b, Vec3<double> p) {
  const Vec3<double> q = in_box_frame(b, p);
  return std::fabs(q.x) < b.half.x && std::fabs(q.y) < b.half.y && std::fabs(q.z) < b.half.z;
}

inline Vec3<double> box_corner(const WorldBox& b, int k) {
  const Vec3<double> sign{k & 1 ? 1.0 : -1.0, k & 2 ? 1.0 : -1.0, k & 4 ? 1.0 : -1.0};
  return b.center + b.axes * Vec3<double>{sign.x * b.half.x, sign.y * b.half.y, sign.z * b.half.z};
}

/// Whether every corner of `inner` lies strictly inside `outer` (then, both being convex, all of it does).
inline bool box_strictly_inside(const WorldBox& inner, const WorldBox& outer) {
  for (int k = 0; k < 8; ++k)
    if (!strictly_inside(outer, box_corner(inner, k))) return false;
  return true;
}

/// Whether the closed solids overlap: no separating axis among the 15 of two boxes. An axis from
/// two near-parallel edges is nearly zero, and rounding could make it separate boxes that touch:
/// each projection is widened by a relative 1e-12 of the boxes' size.
inline bool box_solids_overlap(const WorldBox& a, const WorldBox& b) {
  const Vec3<double> t = b.center - a.center;
  const double size = max_component(a.half) + max_component(b.half);
  const auto separates = [&](Vec3<double> axis) {
    double ra = 0, rb = 0;
    for (int k = 0; k < 3; ++k) {
      ra += a.half[k] * std::fabs(dot(a.axes.column(k), axis));
      rb += b.half[k] * std::fabs(dot(b.axes.column(k), axis));
    }
    const double length = std::sqrt(dot(axis, axis));
    return std::fabs(dot(t, axis)) > ra + rb + 1e-12 * size * length;
  };
  for (int i = 0; i < 3; ++i)
    if (separates(a.axes.column(i)) || separates(b.axes.column(i))) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (separates(cross(a.axes.column(i), b.axes.column(j)))) return false;
  return true;
}

inline bool boxes_meet_double(const WorldBox& a, const WorldBox& b) {
  return box_solids_overlap(a, b) && !box_strictly_inside(a, b) && !box_strictly_inside(b, a);
}

/// A sphere and a box: the box's nearest point within the radius, the sphere not strictly inside the
/// box (every face farther than the radius) and the box not strictly inside the sphere (its farthest
/// corner nearer than the radius), compared on squares.
inline bool sphere_meets_box_double(Vec3<double> center, double radius, const WorldBox& b) {
  const Vec3<double> q = in_box_frame(b, center);
  double nearest = 0, farthest = 0;
  bool sphere_inside = true;
  for (int k = 0; k < 3; ++k) {
    const double d = std::fabs(q[k]);
    const double out = std::max(d - b.half[k], 0.0);
    nearest += out * out;
    farthest += (d + b.half[k]) * (d + b.half[k]);
    sphere_inside = sphere_inside && d + radius < b.half[k];
  }
  const double r2 = radius * radius;
  return nearest <= r2 && !sphere_inside && !(farthest < r2);
}

}  // namespace collide
