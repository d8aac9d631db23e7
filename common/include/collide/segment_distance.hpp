#pragma once
// Squared distances between points, segments and triangles, in double: what a capsule (a segment
// and a radius) is tested by. A segment may have zero length (a point), a triangle zero area (its
// three edges). Host and device share them (COLLIDE_HD), so a device test can give the host's answer.
#include "collide/hd.hpp"
#include "collide/vec.hpp"

namespace collide {

COLLIDE_HD_INLINE double clamp01(double t) { return t < 0 ? 0 : (t > 1 ? 1 : t); }

COLLIDE_HD_INLINE double distance2(Vec3<double> a, Vec3<double> b) {
  const Vec3<double> d = a - b;
  return dot(d, d);
}

/// |p - the nearest point of segment [a, b]|^2.
COLLIDE_HD_INLINE double point_segment_distance2(Vec3<double> p, Vec3<double> a, Vec3<double> b) {
  const Vec3<double> ab = b - a;
  const double length2 = dot(ab, ab);
  const double t = length2 > 0 ? clamp01(dot(p - a, ab) / length2) : 0.0;
  return distance2(p, a + t * ab);
}

/// The least squared distance between segments [p0, p1] and [q0, q1] (Ericson, Real-Time Collision
/// Detection, 5.1.9): the closest parameters clamped to the segments, each in turn.
COLLIDE_HD_INLINE double segment_segment_distance2(Vec3<double> p0, Vec3<double> p1, Vec3<double> q0, Vec3<double> q1) {
  const Vec3<double> d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = dot(d1, d1), e = dot(d2, d2), f = dot(d2, r);
  if (!(a > 0)) return point_segment_distance2(p0, q0, q1);
  if (!(e > 0)) return point_segment_distance2(q0, p0, p1);
  const double c = dot(d1, r), b = dot(d1, d2);
  const double denominator = a * e - b * b;  // >= 0; 0 for parallel segments, where any s will do
  double s = denominator > 0 ? clamp01((b * f - c * e) / denominator) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0) {
    t = 0;
    s = clamp01(-c / a);
  } else if (t > 1) {
    t = 1;
    s = clamp01((b - c) / a);
  }
  const double plain = distance2(p0 + s * d1, q0 + t * d2);
  // Rounding in s and t can only overstate the distance; the four endpoint distances bound it too.
  double best = plain;
  const double ends[4] = {point_segment_distance2(p0, q0, q1), point_segment_distance2(p1, q0, q1),
                          point_segment_distance2(q0, p0, p1), point_segment_distance2(q1, p0, p1)};
  for (double d : ends) best = d < best ? d : best;
  return best;
}

/// |p - the nearest point of triangle t|^2 (Ericson 5.1.5, by the Voronoi regions of its features);
/// a triangle of zero area is its three edges.
COLLIDE_HD_INLINE double point_triangle_distance2(Vec3<double> p, const Triangle<double>& tri) {
  const Vec3<double> a = tri.v[0], b = tri.v[1], c = tri.v[2];
  const Vec3<double> ab = b - a, ac = c - a;
  if (is_zero(cross(ab, ac))) {
    const double e0 = point_segment_distance2(p, a, b), e1 = point_segment_distance2(p, b, c),
                 e2 = point_segment_distance2(p, c, a);
    return e0 < e1 ? (e0 < e2 ? e0 : e2) : (e1 < e2 ? e1 : e2);
  }
  const Vec3<double> ap = p - a;
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return distance2(p, a);
  const Vec3<double> bp = p - b;
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return distance2(p, b);
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return distance2(p, a + (d1 / (d1 - d3)) * ab);
  const Vec3<double> cp = p - c;
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return distance2(p, c);
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return distance2(p, a + (d2 / (d2 - d6)) * ac);
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return distance2(p, b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b));
  const double denominator = 1 / (va + vb + vc);
  return distance2(p, a + (vb * denominator) * ab + (vc * denominator) * ac);
}

/// Whether segment [p0, p1] passes through triangle t (closed), for a proper triangle: the
/// segment's ends on either side of its plane, or on it, and the crossing within the three edges.
COLLIDE_HD_INLINE bool segment_crosses_triangle(Vec3<double> p0, Vec3<double> p1, const Triangle<double>& tri) {
  const Vec3<double> a = tri.v[0], b = tri.v[1], c = tri.v[2];
  const Vec3<double> n = cross(b - a, c - a);
  const double s0 = dot(n, p0 - a), s1 = dot(n, p1 - a);
  if ((s0 > 0 && s1 > 0) || (s0 < 0 && s1 < 0) || s0 == s1) return false;  // s0 == s1: parallel, or in the plane
  const Vec3<double> x = p0 + (s0 / (s0 - s1)) * (p1 - p0);
  return dot(cross(b - a, x - a), n) >= 0 && dot(cross(c - b, x - b), n) >= 0 && dot(cross(a - c, x - c), n) >= 0;
}

/// The least squared distance between segment [p0, p1] and triangle t: 0 where the segment passes
/// through it, else the least of its ends' distances to the triangle and its distances to the three
/// edges (a closest pair has a point at a segment end or on a triangle edge, or the two meet).
COLLIDE_HD_INLINE double segment_triangle_distance2(Vec3<double> p0, Vec3<double> p1, const Triangle<double>& tri) {
  double best = segment_segment_distance2(p0, p1, tri.v[0], tri.v[1]);
  const double e1 = segment_segment_distance2(p0, p1, tri.v[1], tri.v[2]);
  const double e2 = segment_segment_distance2(p0, p1, tri.v[2], tri.v[0]);
  best = e1 < best ? e1 : best;
  best = e2 < best ? e2 : best;
  if (is_zero(cross(tri.v[1] - tri.v[0], tri.v[2] - tri.v[0]))) return best;  // the edges are all of it
  if (!(best > 0)) return best;
  if (segment_crosses_triangle(p0, p1, tri)) return 0;
  const double f0 = point_triangle_distance2(p0, tri), f1 = point_triangle_distance2(p1, tri);
  best = f0 < best ? f0 : best;
  return f1 < best ? f1 : best;
}

}  // namespace collide
