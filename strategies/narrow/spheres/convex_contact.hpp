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

/// Two polytopes in one frame, as readers: their solids overlap, and neither is strictly inside
/// the other. A polytope with vertices both inside and outside the other has a connected surface
/// that crosses the other's: they meet, without a separating axis to look for. Only where every
/// vertex of each lies outside the other (edges that cross, or apart) does the separating-axis test
/// decide. The host and the device run this same code.
template <class A, class B>
COLLIDE_HD bool polytopes_meet(const A& a, const B& b) {
  const double reach = a.radius() + b.radius();
  if (distance2(a.center(), b.center()) > reach * reach * (1 + 1e-12)) return false;
  const double slack = 1e-12 * reach;
  // The axis between the centres first: most candidates that are apart are apart along it, for one
  // projection of each's vertices. Apart by more than the slack along any axis, they are apart by
  // more than it along one of the faces' or edges' axes below too: the same answer, sooner.
  if (apart_along(a, b, b.center() - a.center(), slack)) return false;
  const int b_in_a = vertices_against(b, a);
  if (b_in_a == 0) return true;
  if (b_in_a == 1) return false;  // b strictly inside a
  const int a_in_b = vertices_against(a, b);
  if (a_in_b == 0) return true;
  if (a_in_b == 1) return false;  // a strictly inside b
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
