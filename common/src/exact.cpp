#include "collide/exact.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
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

}  // namespace collide
