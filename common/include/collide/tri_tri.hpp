#pragma once
// Triangle-triangle intersection tests on closed triangles: touching counts as intersecting.
// Both are templated on the arithmetic type and compile for host and device.
#include "collide/vec.hpp"

namespace collide {

enum class TriTest { Sat, Moller };

namespace detail {

// Closed intervals: only a gap between the projections wider than `slack` times the axis's
// 1-norm proves separation. The plain test has no slack (a strict gap); the conservative one
// widens it by its error bound.
template <class T>
COLLIDE_HD_INLINE bool separates(Vec3<T> axis, const Vec3<T> (&p)[3], const Vec3<T> (&q)[3], T slack = T(0)) {
  const T p0 = dot(axis, p[0]), p1 = dot(axis, p[1]), p2 = dot(axis, p[2]);
  const T q0 = dot(axis, q[0]), q1 = dot(axis, q[1]), q2 = dot(axis, q[2]);
  const T pmin = std::fmin(p0, std::fmin(p1, p2)), pmax = std::fmax(p0, std::fmax(p1, p2));
  const T qmin = std::fmin(q0, std::fmin(q1, q2)), qmax = std::fmax(q0, std::fmax(q1, q2));
  const T margin = slack == T(0) ? T(0) : slack * (std::fabs(axis.x) + std::fabs(axis.y) + std::fabs(axis.z));
  return pmax + margin < qmin || qmax + margin < pmin;
}

template <class T>
COLLIDE_HD_INLINE Vec3<T> longest(const Vec3<T> (&e)[3]) {
  Vec3<T> best = e[0];
  if (dot(e[1], e[1]) > dot(best, best)) best = e[1];
  if (dot(e[2], e[2]) > dot(best, best)) best = e[2];
  return best;
}

// Axes that complete the separating-axis test when a triangle has zero area (a segment or a point),
// where RAPID's in-plane axes (edge x own normal) vanish. Every axis here is a valid separating
// direction, so adding them never hides a contact; together they make the test complete for
// segment-triangle, point-triangle, segment-segment, segment-point and point-point.
template <class T>
COLLIDE_HD bool degenerate_separated(const Vec3<T> (&p)[3], const Vec3<T> (&q)[3], const Vec3<T> (&e)[3],
                                     const Vec3<T> (&f)[3], Vec3<T> n, Vec3<T> m, T slack) {
  if (!is_zero(m)) {  // p is a segment or a point, q a proper triangle
    COLLIDE_UNROLL
    for (int i = 0; i < 3; ++i)
      if (separates(cross(f[i], m), p, q, slack) || separates(cross(e[i], m), p, q, slack)) return true;
    return false;
  }
  if (!is_zero(n)) {  // q is a segment or a point, p a proper triangle
    COLLIDE_UNROLL
    for (int i = 0; i < 3; ++i)
      if (separates(cross(e[i], n), p, q, slack) || separates(cross(f[i], n), p, q, slack)) return true;
    return false;
  }
  // Both are segments or points: the longest edge spans each one's hull.
  const Vec3<T> a = longest(e), b = longest(f), c = cross(a, b), d = q[0] - p[0];
  const Vec3<T> axes[7] = {cross(a, c), cross(b, c), a, b, cross(a, cross(d, a)), cross(b, cross(d, b)), d};
  for (const Vec3<T>& axis : axes)
    if (separates(axis, p, q, slack)) return true;
  return false;
}

template <class T>
COLLIDE_HD_INLINE T orient2d(T ax, T ay, T bx, T by, T cx, T cy) {
  return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
}

template <class T>
COLLIDE_HD_INLINE int sign(T v) {
  return (v > T(0)) - (v < T(0));
}

// Closed segments p1p2 and q1q2 in the plane.
template <class T>
COLLIDE_HD bool segments_intersect_2d(const T* p1, const T* p2, const T* q1, const T* q2) {
  const int o1 = sign(orient2d(p1[0], p1[1], p2[0], p2[1], q1[0], q1[1]));
  const int o2 = sign(orient2d(p1[0], p1[1], p2[0], p2[1], q2[0], q2[1]));
  const int o3 = sign(orient2d(q1[0], q1[1], q2[0], q2[1], p1[0], p1[1]));
  const int o4 = sign(orient2d(q1[0], q1[1], q2[0], q2[1], p2[0], p2[1]));
  if (o1 == 0 && o2 == 0 && o3 == 0 && o4 == 0) {  // collinear: the extents must overlap
    for (int k = 0; k < 2; ++k)
      if (std::fmax(p1[k], p2[k]) < std::fmin(q1[k], q2[k]) || std::fmax(q1[k], q2[k]) < std::fmin(p1[k], p2[k]))
        return false;
    return true;
  }
  return o1 * o2 <= 0 && o3 * o4 <= 0;
}

template <class T>
COLLIDE_HD bool point_in_triangle_2d(const T* p, const T (&t)[3][2]) {
  const int o1 = sign(orient2d(t[0][0], t[0][1], t[1][0], t[1][1], p[0], p[1]));
  const int o2 = sign(orient2d(t[1][0], t[1][1], t[2][0], t[2][1], p[0], p[1]));
  const int o3 = sign(orient2d(t[2][0], t[2][1], t[0][0], t[0][1], p[0], p[1]));
  return (o1 >= 0 && o2 >= 0 && o3 >= 0) || (o1 <= 0 && o2 <= 0 && o3 <= 0);
}

// Coplanar proper triangles: drop the normal's dominant axis and test in 2-D.
template <class T>
COLLIDE_HD bool coplanar_intersect(Vec3<T> normal, const Vec3<T> (&p)[3], const Vec3<T> (&q)[3]) {
  const Vec3<T> an = abs(normal);
  int i0 = 1, i1 = 2;  // kept coordinates
  if (an.y >= an.x && an.y >= an.z) {
    i0 = 0;
    i1 = 2;
  } else if (an.z >= an.x && an.z >= an.y) {
    i0 = 0;
    i1 = 1;
  }
  T a[3][2], b[3][2];
  for (int k = 0; k < 3; ++k) {
    a[k][0] = p[k][i0];
    a[k][1] = p[k][i1];
    b[k][0] = q[k][i0];
    b[k][1] = q[k][i1];
  }
  COLLIDE_UNROLL
  for (int i = 0; i < 3; ++i) COLLIDE_UNROLL
  for (int j = 0; j < 3; ++j)
    if (segments_intersect_2d(a[i], a[(i + 1) % 3], b[j], b[(j + 1) % 3])) return true;
  return point_in_triangle_2d(a[0], b) || point_in_triangle_2d(b[0], a);
}

// v[k] by selects: indexed by a value known only at run time, the array would live in local
// memory on the device.
template <class T>
COLLIDE_HD_INLINE T pick(const T (&v)[3], int k) {
  return k == 0 ? v[0] : (k == 1 ? v[1] : v[2]);
}

// Where the triangle with signed plane distances d crosses the line, as an interval of the
// projected coordinates pr (Moller 1997). Returns false when all three distances are zero.
template <class T>
COLLIDE_HD bool plane_interval(const T (&pr)[3], const T (&d)[3], T& lo, T& hi) {
  int alone;  // the vertex on its own side of the other triangle's plane
  if (d[0] * d[1] > T(0)) alone = 2;
  else if (d[0] * d[2] > T(0)) alone = 1;
  else if (d[1] * d[2] > T(0) || d[0] != T(0)) alone = 0;
  else if (d[1] != T(0)) alone = 1;
  else if (d[2] != T(0)) alone = 2;
  else return false;
  const int u = (alone + 1) % 3, w = (alone + 2) % 3;
  const T p_alone = pick(pr, alone), d_alone = pick(d, alone);
  const T a = p_alone + (pick(pr, u) - p_alone) * d_alone / (d_alone - pick(d, u));
  const T b = p_alone + (pick(pr, w) - p_alone) * d_alone / (d_alone - pick(d, w));
  lo = std::fmin(a, b);
  hi = std::fmax(a, b);
  return true;
}

// Edge i of a triangle, from vertex i to the next.
template <class T>
COLLIDE_HD_INLINE Vec3<T> edge(const Vec3<T> (&p)[3], int i) {
  return p[(i + 1) % 3] - p[i];
}

template <class T>
COLLIDE_HD_INLINE void shift_to_origin(const Triangle<T>& a, const Triangle<T>& b, Vec3<T> (&p)[3], Vec3<T> (&q)[3]) {
  // Relative to a's first vertex, so that products are of small differences (as RAPID does).
  const Vec3<T> o = a.v[0];
  for (int k = 0; k < 3; ++k) {
    p[k] = a.v[k] - o;
    q[k] = b.v[k] - o;
  }
}

}  // namespace detail

/// RAPID's division-free separating-axis test: both normals, the nine edge-edge cross products,
/// and the six in-plane edge normals that decide coplanar pairs; degenerate (zero-area)
/// triangles get the extra axes that make the test exact for segments and points.
///
/// With a `slack`, an axis proves separation only by a gap wider than slack times its 1-norm.
/// Any direction that separates the exact triangles' projections proves them disjoint, so where
/// `slack` bounds how far the computed projections may be from those of the triangles the answer
/// must hold for (their vertices' displacement plus this test's own rounding, per unit of axis),
/// the test never reports disjoint triangles that touch: the conservative mode.
template <class T>
COLLIDE_HD bool triangles_intersect_sat(const Triangle<T>& a, const Triangle<T>& b, T slack = T(0)) {
  using detail::edge;
  using detail::separates;
  Vec3<T> p[3], q[3];
  detail::shift_to_origin(a, b, p, q);
  // Edges are recomputed where used rather than held (the same differences, so the same axes):
  // on a GPU, holding all six in double for the whole test costs 36 registers a thread.
  const Vec3<T> n = cross(edge(p, 0), edge(p, 1)), m = cross(edge(q, 0), edge(q, 1));
  if (separates(n, p, q, slack) || separates(m, p, q, slack)) return false;
  COLLIDE_UNROLL
  for (int i = 0; i < 3; ++i) COLLIDE_UNROLL
  for (int j = 0; j < 3; ++j)
    if (separates(cross(edge(p, i), edge(q, j)), p, q, slack)) return false;
  if (is_zero(n) || is_zero(m)) {
    const Vec3<T> e[3] = {edge(p, 0), edge(p, 1), edge(p, 2)}, f[3] = {edge(q, 0), edge(q, 1), edge(q, 2)};
    return !detail::degenerate_separated(p, q, e, f, n, m, slack);
  }
  COLLIDE_UNROLL
  for (int i = 0; i < 3; ++i)
    if (separates(cross(edge(p, i), n), p, q, slack) || separates(cross(edge(q, i), m), p, q, slack)) return false;
  return true;
}

/// Moller's interval test ("A Fast Triangle-Triangle Intersection Test", 1997): plane-side
/// rejections, then overlap of the two intervals on the planes' intersection line; coplanar
/// pairs are decided in 2-D with closed edge and containment tests. Degenerate triangles have
/// no plane, so they go to the separating-axis test.
template <class T>
COLLIDE_HD bool triangles_intersect_moller(const Triangle<T>& a, const Triangle<T>& b) {
  Vec3<T> p[3], q[3];
  detail::shift_to_origin(a, b, p, q);
  const Vec3<T> n1 = cross(p[1] - p[0], p[2] - p[0]);
  const Vec3<T> n2 = cross(q[1] - q[0], q[2] - q[0]);
  if (is_zero(n1) || is_zero(n2)) return triangles_intersect_sat(a, b);
  // Signed distances (scaled) of q's vertices from p's plane, and of p's from q's.
  const T dq[3] = {dot(n1, q[0] - p[0]), dot(n1, q[1] - p[0]), dot(n1, q[2] - p[0])};
  if (dq[0] * dq[1] > T(0) && dq[0] * dq[2] > T(0)) return false;
  const T dp[3] = {dot(n2, p[0] - q[0]), dot(n2, p[1] - q[0]), dot(n2, p[2] - q[0])};
  if (dp[0] * dp[1] > T(0) && dp[0] * dp[2] > T(0)) return false;
  if (dq[0] == T(0) && dq[1] == T(0) && dq[2] == T(0)) return detail::coplanar_intersect(n1, p, q);
  const Vec3<T> line = abs(cross(n1, n2));
  const int axis = (line.x >= line.y && line.x >= line.z) ? 0 : (line.y >= line.z ? 1 : 2);
  const T pp[3] = {p[0][axis], p[1][axis], p[2][axis]};
  const T qp[3] = {q[0][axis], q[1][axis], q[2][axis]};
  T plo, phi, qlo, qhi;
  if (!detail::plane_interval(pp, dp, plo, phi) || !detail::plane_interval(qp, dq, qlo, qhi))
    return detail::coplanar_intersect(n1, p, q);
  return !(phi < qlo || qhi < plo);
}

template <class T>
COLLIDE_HD_INLINE bool triangles_intersect(TriTest test, const Triangle<T>& a, const Triangle<T>& b) {
  return test == TriTest::Moller ? triangles_intersect_moller(a, b) : triangles_intersect_sat(a, b);
}

}  // namespace collide
