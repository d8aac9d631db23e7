#pragma once
// When an analytic convex polytope meets a polytope (or a box, as the polytope it is), a sphere or a
// capsule: their closed solids overlap and neither lies strictly inside the other (the surface rule
// for two convex solids). Everything is computed in the first polytope's model frame. Two
// polytopes overlap iff no separating axis exists among both's face normals and the cross products
// of edge pairs that make a face of their Minkowski difference (Gregorius's Gauss-map pruning: the
// other edge pairs cannot separate); each projection is widened by a relative 1e-12 of their size,
// as for boxes, so that near-parallel edges cannot separate polytopes that touch. In double:
// rounding may flip pairs within it of touching.
#include <algorithm>
#include <cmath>
#include <vector>

#include "collide/convex.hpp"
#include "collide/hd.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"

namespace collide {

/// The similarity map from one object's model frame into another's: x -> linear x + translation,
/// linear = scale * rotation.
struct RelativeMap {
  Mat3<double> linear, rotation;
  Vec3<double> translation;
  double scale;
  COLLIDE_HD_INLINE Vec3<double> apply(Vec3<double> x) const { return linear * x + translation; }
};

/// Object b's model frame into object a's, for similarity poses (a's inverse is L^T / s^2); a Pose
/// on the host, a DevicePose on the device.
template <class PoseType>
COLLIDE_HD_INLINE RelativeMap relative_map(const PoseType& a, const PoseType& b) {
  const double inv = 1.0 / (a.scale * a.scale);
  const Mat3<double> at = transpose(a.affine.linear);
  RelativeMap m;
  m.linear = inv * (at * b.affine.linear);
  m.translation = inv * (at * (b.affine.translation - a.affine.translation));
  m.scale = b.scale / a.scale;
  m.rotation = (1.0 / m.scale) * m.linear;
  return m;
}

/// A point of the world in an object's model frame.
inline Vec3<double> to_model(const Pose& pose, Vec3<double> p) {
  return (1.0 / (pose.scale * pose.scale)) * transpose_mul(pose.affine.linear, p - pose.affine.translation);
}

/// A polytope moved by a map, what the tests read of it: vertices, face planes, edges.
struct PlacedPolytope {
  std::vector<Vec3<double>> vertices, normals;
  std::vector<double> offsets;
  std::vector<ConvexPolytope::Edge> edges;
  Vec3<double> center;
  double radius;
};

inline void place(const ConvexPolytope& p, const RelativeMap& m, PlacedPolytope& out) {
  out.vertices.resize(p.vertices.size());
  for (std::size_t i = 0; i < p.vertices.size(); ++i) out.vertices[i] = m.apply(p.vertices[i]);
  out.normals.resize(p.normals.size());
  out.offsets.resize(p.normals.size());
  for (std::size_t f = 0; f < p.normals.size(); ++f) {
    out.normals[f] = m.rotation * p.normals[f];
    out.offsets[f] = m.scale * p.offsets[f] + dot(out.normals[f], m.translation);
  }
  out.edges.resize(p.edges.size());
  for (std::size_t e = 0; e < p.edges.size(); ++e)
    out.edges[e] = {p.edges[e].a, p.edges[e].b, m.rotation * p.edges[e].n0, m.rotation * p.edges[e].n1,
                    m.rotation * p.edges[e].arc};
  out.center = m.apply(p.center);
  out.radius = m.scale * p.radius;
}

/// What the polytope tests read of a polytope, by index, on the host or the device: a reader has
/// vertex_count(), vertex(i), face_count(), normal(f), offset(f) (the face's plane: inside below),
/// edge_count(), edge(e), center() and radius(). HostPolytope reads a ConvexPolytope or a
/// PlacedPolytope; the device reads its own arrays, mapped into the other's frame as it goes.
template <class P>
struct HostPolytope {
  const P& p;
  uint32_t vertex_count() const { return uint32_t(p.vertices.size()); }
  Vec3<double> vertex(uint32_t i) const { return p.vertices[i]; }
  uint32_t face_count() const { return uint32_t(p.normals.size()); }
  Vec3<double> normal(uint32_t f) const { return p.normals[f]; }
  double offset(uint32_t f) const { return p.offsets[f]; }
  uint32_t edge_count() const { return uint32_t(p.edges.size()); }
  ConvexPolytope::Edge edge(uint32_t e) const { return p.edges[e]; }
  Vec3<double> center() const { return p.center; }
  double radius() const { return p.radius; }
};

/// Whether some face plane of `faces` has every vertex of `other` beyond it by more than the slack.
template <class F, class V>
COLLIDE_HD bool a_face_separates(const F& faces, const V& other, double slack) {
  for (uint32_t f = 0; f < faces.face_count(); ++f) {
    const Vec3<double> n = faces.normal(f);
    double nearest = 1e300;
    for (uint32_t i = 0; i < other.vertex_count(); ++i) nearest = fmin(nearest, dot(n, other.vertex(i)));
    if (nearest - faces.offset(f) > slack) return true;
  }
  return false;
}

/// Whether every vertex of `b` lies beyond every vertex of `a` along `axis` by more than the slack
/// (of a unit axis): a separating axis, which proves the solids apart.
template <class A, class B>
COLLIDE_HD bool apart_along(const A& a, const B& b, Vec3<double> axis, double slack) {
  const double length = sqrt(dot(axis, axis));
  if (!(length > 0)) return false;
  double a_most = -1e300;
  for (uint32_t i = 0; i < a.vertex_count(); ++i) a_most = fmax(a_most, dot(axis, a.vertex(i)));
  const double b_least_apart = a_most + slack * length;
  for (uint32_t i = 0; i < b.vertex_count(); ++i)
    if (!(dot(axis, b.vertex(i)) > b_least_apart)) return false;
  return true;
}

/// The vertex of `p` farthest along d.
template <class P>
COLLIDE_HD Vec3<double> farthest_vertex(const P& p, Vec3<double> d) {
  Vec3<double> best = p.vertex(0);
  double most = dot(d, best);
  for (uint32_t i = 1; i < p.vertex_count(); ++i) {
    const Vec3<double> v = p.vertex(i);
    const double x = dot(d, v);
    if (x > most) {
      most = x;
      best = v;
    }
  }
  return best;
}

/// A face of a GJK simplex with vertex `newest` (the last point added) and `u`, `v`, its normal
/// turned away from `opposite` (the simplex's other vertex): whether the origin lies beyond it.
COLLIDE_HD_INLINE bool origin_beyond(Vec3<double> newest, Vec3<double> u, Vec3<double> v, Vec3<double> opposite,
                                     Vec3<double>& normal) {
  normal = cross(u - newest, v - newest);
  if (dot(normal, opposite - newest) > 0) normal = -normal;
  return dot(normal, -newest) > 0;
}

/// How far inside a face the origin lies, where `normal` is the face's, outward, and `on` a point
/// of it (negative: outside).
COLLIDE_HD_INLINE double origin_depth(Vec3<double> normal, Vec3<double> on) {
  const double length = sqrt(dot(normal, normal));
  return length > 0 ? dot(normal, on) / length : 0.0;
}

/// What the search of a - b found: an axis along which b may lie apart from a (`apart`: a support
/// point of a - b fell short of the origin along it, so every vertex of b lies beyond every vertex
/// of a there, up to rounding); or a tetrahedron of a - b holding the origin deeper than the margin
/// below each face (`overlap`: the solids overlap along every axis by more than it); or neither
/// (degenerate, or out of steps).
struct SeparationSearch {
  Vec3<double> axis{0, 0, 0};
  bool apart = false, overlap = false;
};

/// The search of Gilbert, Johnson and Keerthi over the Minkowski difference a - b, from the
/// centres' axis, for at most `steps` support points. Only evidence: apart_along proves an axis,
/// and `overlap` needs the origin `margin` inside, far beyond the rounding of the support points
/// and of the separating-axis tests that it spares; rounding in the search itself can only make
/// it find neither.
template <class A, class B>
COLLIDE_HD SeparationSearch search_separation(const A& a, const B& b, int steps, double margin) {
  const auto support = [&](Vec3<double> d) { return farthest_vertex(a, d) - farthest_vertex(b, -d); };
  SeparationSearch found;
  Vec3<double> d = b.center() - a.center();
  if (!(dot(d, d) > 0)) d = Vec3<double>{1, 0, 0};
  Vec3<double> s[4];  // the simplex, s[n - 1] the newest point
  int n = 0;
  for (int step = 0; step < steps; ++step) {
    const Vec3<double> p = support(d);
    if (dot(p, d) < 0) {  // the whole of a - b on the far side of the origin
      found.axis = d;
      found.apart = true;
      return found;
    }
    s[n++] = p;
    // The simplex's feature nearest the origin, the next direction from it towards the origin.
    if (n == 1) {
      d = -p;
    } else if (n == 2) {
      const Vec3<double> ab = s[0] - p;
      d = cross(cross(ab, -p), ab);
      if (dot(ab, -p) <= 0) {
        s[0] = p;
        n = 1;
        d = -p;
      }
    } else if (n == 3) {
      // The origin beyond an edge from the newest point: that edge (or the point alone); else above
      // or below the face.
      const Vec3<double> ab = s[1] - p, ac = s[0] - p, abc = cross(ab, ac);
      const bool beyond_ac = dot(cross(abc, ac), -p) > 0, beyond_ab = dot(cross(ab, abc), -p) > 0;
      if (beyond_ac && dot(ac, -p) > 0) {
        s[1] = p;
        n = 2;
        d = cross(cross(ac, -p), ac);
      } else if ((beyond_ac || beyond_ab) && dot(ab, -p) > 0) {
        s[0] = s[1];
        s[1] = p;
        n = 2;
        d = cross(cross(ab, -p), ab);
      } else if (beyond_ac || beyond_ab) {
        s[0] = p;
        n = 1;
        d = -p;
      } else {
        d = dot(abc, -p) > 0 ? abc : -abc;
      }
    } else {
      // A tetrahedron: the origin beyond one of the three faces through the newest point keeps
      // that face; beyond none, the tetrahedron holds it (the face opposite the newest point held
      // it below when that point was sought).
      Vec3<double> n0, n1, n2;
      if (origin_beyond(p, s[2], s[1], s[0], n0)) {
        s[0] = s[1];
        s[1] = s[2];
        d = n0;
      } else if (origin_beyond(p, s[1], s[0], s[2], n1)) {
        d = n1;  // s[0] and s[1] stay
      } else if (origin_beyond(p, s[0], s[2], s[1], n2)) {
        s[1] = s[2];
        d = n2;
      } else {
        Vec3<double> base = cross(s[1] - s[0], s[2] - s[0]);
        if (dot(base, p - s[0]) > 0) base = -base;
        found.overlap = origin_depth(n0, p) > margin && origin_depth(n1, p) > margin && origin_depth(n2, p) > margin &&
                        origin_depth(base, s[0]) > margin;
        return found;
      }
      s[2] = p;
      n = 3;
    }
    if (!(dot(d, d) > 0)) return found;  // the origin on the simplex: touching, or rounding
  }
  return found;
}

/// Where a point lies against a polytope's face planes.
enum class Side { Inside, On, Outside };  // Inside: strictly, below every plane

template <class P>
COLLIDE_HD Side side_of(const P& p, Vec3<double> v) {
  Side side = Side::Inside;
  for (uint32_t f = 0; f < p.face_count(); ++f) {
    const double s = dot(p.normal(f), v) - p.offset(f);
    if (s > 0) return Side::Outside;
    if (s == 0) side = Side::On;
  }
  return side;
}

/// How the vertices of `inner` lie against `outer`: 1 if all strictly inside, -1 if all outside,
/// 0 if some inside and some outside, or one on its surface (then the two surfaces meet).
template <class A, class B>
COLLIDE_HD int vertices_against(const A& inner, const B& outer) {
  bool inside = false, outside = false;
  for (uint32_t i = 0; i < inner.vertex_count(); ++i) {
    const Side s = side_of(outer, inner.vertex(i));
    if (s == Side::On) return 0;
    if (s == Side::Inside) inside = true;
    else outside = true;
    if (inside && outside) return 0;
  }
  return inside ? 1 : -1;
}

/// The decision of polytopes_meet after its search (`overlap`: the search's), by the vertices and
/// the separating axes alone. A polytope with vertices both inside and outside the other has a
/// connected surface that crosses the other's: they meet, without a separating axis to look for.
/// Only where every vertex of each lies outside the other (edges that cross, or apart) do the axes
/// decide.
template <class A, class B>
COLLIDE_HD bool polytopes_meet_by_axes(const A& a, const B& b, double slack, bool overlap) {
  const int b_in_a = vertices_against(b, a);
  if (b_in_a == 0) return true;
  if (b_in_a == 1) return false;  // b strictly inside a
  const int a_in_b = vertices_against(a, b);
  if (a_in_b == 0) return true;
  if (a_in_b == 1) return false;  // a strictly inside b
  if (overlap) return true;
  if (a_face_separates(a, b, slack)) return false;
  if (a_face_separates(b, a, slack)) return false;
  const Vec3<double> a_center = a.center();
  for (uint32_t i = 0; i < a.edge_count(); ++i) {
    const ConvexPolytope::Edge ea = a.edge(i);
    const Vec3<double> pa = a.vertex(ea.a), da = a.vertex(ea.b) - pa;
    for (uint32_t j = 0; j < b.edge_count(); ++j) {
      const ConvexPolytope::Edge eb = b.edge(j);
      // The arcs of the two edges on the Gauss map (b's negated) cross: a face of the Minkowski
      // difference, and so an axis to test.
      const double cba = -dot(eb.n0, ea.arc), dba = -dot(eb.n1, ea.arc), adc = dot(ea.n0, eb.arc),
                   bdc = dot(ea.n1, eb.arc);
      if (!(cba * dba < 0 && adc * bdc < 0 && cba * bdc > 0)) continue;
      const Vec3<double> pb = b.vertex(eb.a), db = b.vertex(eb.b) - pb;
      Vec3<double> axis = cross(da, db);
      const double length2 = dot(axis, axis);
      if (!(length2 > 1e-24 * dot(da, da) * dot(db, db))) continue;  // parallel: the faces' axes cover it
      if (dot(axis, pa - a_center) < 0) axis = -axis;                // outward from a at its edge
      if (dot(axis, pb - pa) > slack * sqrt(length2)) return false;
    }
  }
  return true;  // overlapping, and neither inside the other (each has a vertex outside)
}

/// The support points polytopes_meet's search takes at most, and how deep inside a - b (relative to
/// the two radii's sum) the origin must lie for the search's overlap to stand for the axes'.
inline constexpr int kSeparatingSteps = 16;
inline constexpr double kOverlapMargin = 1e-9;

/// Two polytopes in one frame, as readers: their solids overlap, and neither is strictly inside
/// the other. GJK's search first, from the centres' axis: most candidates that are apart are proved
/// so in a few projections of each's vertices. Apart by more than the slack along any axis, they
/// are apart by more than it along one of the faces' or edges' axes too; overlapping by more than
/// the margin along every axis, no axis separates them: the answer of the vertices and the axes
/// alone (polytopes_meet_by_axes without the search's overlap), sooner. The host and the device
/// run this same code.
template <class A, class B>
COLLIDE_HD bool polytopes_meet(const A& a, const B& b) {
  const double reach = a.radius() + b.radius();
  if (distance2(a.center(), b.center()) > reach * reach * (1 + 1e-12)) return false;
  const double slack = 1e-12 * reach;
  const SeparationSearch found = search_separation(a, b, kSeparatingSteps, kOverlapMargin * reach);
  if (found.apart && apart_along(a, b, found.axis, slack)) return false;
  return polytopes_meet_by_axes(a, b, slack, found.overlap);
}

/// polytopes_meet on two ConvexPolytopes or PlacedPolytopes in one frame.
template <class A, class B>
bool polytopes_meet_double(const A& a, const B& b) {
  return polytopes_meet(HostPolytope<A>{a}, HostPolytope<B>{b});
}

/// A polytope (in its model frame) and a capsule or a sphere (a == b) in the same frame: the
/// segment within the radius of the solid (0 where it enters it), the capsule not strictly inside
/// (each end farther than the radius inside every face) and the polytope not strictly inside (every
/// vertex nearer the segment than the radius).
inline bool polytope_meets_capsule_double(const ConvexPolytope& p, const WorldCapsule& c) {
  const double r = c.radius, r2 = r * r;
  if (point_segment_distance2(p.center, c.a, c.b) > (p.radius + r) * (p.radius + r)) return false;
  // Clip the segment to the solid's planes; what is left lies inside it.
  double enter = 0, leave = 1;
  bool ends_inside = true;  // both ends inside every face, farther than the radius
  for (std::size_t f = 0; f < p.normals.size(); ++f) {
    const double sa = dot(p.normals[f], c.a) - p.offsets[f], sb = dot(p.normals[f], c.b) - p.offsets[f];
    if (sa > r && sb > r) return false;  // beyond one plane by more than the radius
    ends_inside = ends_inside && sa < -r && sb < -r;
    if (sa > 0 && sb > 0) {
      leave = -1;
    } else if (sa > 0 || sb > 0) {
      const double t = sa / (sa - sb);
      if (sa > 0) enter = std::max(enter, t);
      else leave = std::min(leave, t);
    }
  }
  if (ends_inside) return false;
  bool overlap = enter <= leave;
  if (!overlap)
    for (const Triangle<double>& t : p.triangles)
      if (segment_triangle_distance2(c.a, c.b, t) <= r2) {
        overlap = true;
        break;
      }
  if (!overlap) return false;
  for (const Vec3<double>& v : p.vertices)
    if (!(point_segment_distance2(v, c.a, c.b) < r2)) return true;
  return false;  // every vertex strictly inside the capsule
}

}  // namespace collide
