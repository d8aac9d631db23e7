#include "collide/exact.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/intersections.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <variant>

namespace collide {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Segment = Kernel::Segment_3;
using Triangle3 = Kernel::Triangle_3;
using Shape = std::variant<Point, Segment, Triangle3>;

Point point(Vec3<double> v) { return {v.x, v.y, v.z}; }

// What a triangle is, exactly: a point when its vertices coincide, the segment between its two
// outer vertices when they are collinear, else a triangle.
Shape shape_of(const Triangle<double>& t) {
  const Point p = point(t.v[0]), q = point(t.v[1]), r = point(t.v[2]);
  if (!CGAL::collinear(p, q, r)) return Triangle3(p, q, r);
  if (p == q && q == r) return p;
  if (CGAL::collinear_are_ordered_along_line(p, q, r)) return Segment(p, r);
  if (CGAL::collinear_are_ordered_along_line(q, p, r)) return Segment(q, r);
  return Segment(p, q);  // r lies between p and q
}

struct Intersects {
  bool operator()(const Point& a, const Point& b) const { return a == b; }
  bool operator()(const Point& a, const Segment& b) const { return b.has_on(a); }
  bool operator()(const Point& a, const Triangle3& b) const { return b.has_on(a); }
  bool operator()(const Segment& a, const Segment& b) const { return CGAL::do_intersect(a, b); }
  bool operator()(const Segment& a, const Triangle3& b) const { return CGAL::do_intersect(a, b); }
  bool operator()(const Triangle3& a, const Triangle3& b) const { return CGAL::do_intersect(a, b); }
  template <class A, class B>
  bool operator()(const A& a, const B& b) const {
    return (*this)(b, a);
  }
};

}  // namespace

bool exact_triangles_intersect(const Triangle<double>& a, const Triangle<double>& b) {
  return std::visit(Intersects{}, shape_of(a), shape_of(b));
}

bool exact_spheres_meet(Vec3<double> c1, double r1, Vec3<double> c2, double r2) {
  using Q = CGAL::Exact_rational;
  Q d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const Q d = Q(c1[k]) - Q(c2[k]);
    d2 += d * d;
  }
  const Q sum = Q(r1) + Q(r2), difference = Q(r1) - Q(r2);
  return difference * difference <= d2 && d2 <= sum * sum;
}

namespace {

// Capsules in exact rationals: every coordinate, radius and squared distance exact.
using QKernel = CGAL::Simple_cartesian<CGAL::Exact_rational>;
using Q = QKernel::FT;
using QPoint = QKernel::Point_3;
using QSegment = QKernel::Segment_3;
using QTriangle = QKernel::Triangle_3;

QPoint qpoint(Vec3<double> v) { return {Q(v.x), Q(v.y), Q(v.z)}; }

Q point_segment2(const QPoint& p, const QPoint& a, const QPoint& b) {
  return a == b ? CGAL::squared_distance(p, a) : CGAL::squared_distance(p, QSegment(a, b));
}

Q segment_segment2(const QPoint& a0, const QPoint& a1, const QPoint& b0, const QPoint& b1) {
  if (a0 == a1) return point_segment2(a0, b0, b1);
  if (b0 == b1) return point_segment2(b0, a0, a1);
  return CGAL::squared_distance(QSegment(a0, a1), QSegment(b0, b1));
}

// As segment_triangle_distance2: 0 where the segment meets the triangle, else the least of its
// ends' distances to the triangle and its distances to the triangle's edges.
Q segment_triangle2(const QPoint& a, const QPoint& b, const QPoint (&t)[3]) {
  Q best = segment_segment2(a, b, t[0], t[1]);
  best = std::min<Q>(best, segment_segment2(a, b, t[1], t[2]));
  best = std::min<Q>(best, segment_segment2(a, b, t[2], t[0]));
  if (CGAL::collinear(t[0], t[1], t[2]) || CGAL::is_zero(best)) return best;
  const QTriangle tri(t[0], t[1], t[2]);
  if (a == b ? tri.has_on(a) : CGAL::do_intersect(QSegment(a, b), tri)) return Q(0);
  best = std::min<Q>(best, CGAL::squared_distance(a, tri));
  return std::min<Q>(best, CGAL::squared_distance(b, tri));
}

}  // namespace

bool exact_capsules_meet(Vec3<double> a0, Vec3<double> a1, double ra, Vec3<double> b0, Vec3<double> b1, double rb) {
  const QPoint p0 = qpoint(a0), p1 = qpoint(a1), q0 = qpoint(b0), q1 = qpoint(b1);
  const Q sum = Q(ra) + Q(rb);
  if (segment_segment2(p0, p1, q0, q1) > sum * sum) return false;
  // Strictly inside: both ends of the inner segment nearer the outer one than the radii's difference.
  const auto inside = [](const QPoint& i0, const QPoint& i1, const Q& ri, const QPoint& o0, const QPoint& o1,
                         const Q& ro) {
    const Q room = ro - ri;
    return CGAL::is_positive(room) && point_segment2(i0, o0, o1) < room * room &&
           point_segment2(i1, o0, o1) < room * room;
  };
  return !inside(p0, p1, Q(ra), q0, q1, Q(rb)) && !inside(q0, q1, Q(rb), p0, p1, Q(ra));
}

bool exact_capsule_meets_triangle(Vec3<double> a, Vec3<double> b, double r, const Triangle<double>& t) {
  const QPoint p = qpoint(a), q = qpoint(b);
  const QPoint v[3] = {qpoint(t.v[0]), qpoint(t.v[1]), qpoint(t.v[2])};
  const Q r2 = Q(r) * Q(r);
  if (segment_triangle2(p, q, v) > r2) return false;
  for (const QPoint& corner : v)
    if (point_segment2(corner, p, q) >= r2) return true;
  return false;  // the triangle strictly inside the capsule
}

}  // namespace collide
