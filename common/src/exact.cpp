#include "collide/exact.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/intersections.h>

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

}  // namespace collide
