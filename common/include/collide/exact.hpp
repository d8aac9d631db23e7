#pragma once
// The exact oracle: do two triangles, given by their double coordinates, intersect? Decided with
// CGAL's exact predicates (Exact_predicates_inexact_constructions_kernel), so the answer is the
// true one for those coordinates, however close they come. Degenerate triangles are tested as
// the segments or points they are (CGAL's triangle tests need proper triangles).
#include "collide/vec.hpp"

namespace collide {

bool exact_triangles_intersect(const Triangle<double>& a, const Triangle<double>& b);

/// Do two spheres' surfaces meet, |r1 - r2| <= |c1 - c2| <= r1 + r2, for these double values? The
/// squared distances in exact rationals: the true answer, touching included.
bool exact_spheres_meet(Vec3<double> c1, double r1, Vec3<double> c2, double r2);

/// Do two capsules' surfaces meet (the segments [a0, a1] and [b0, b1] within ra + rb, neither
/// capsule strictly inside the other), for these double values? A segment may have zero length (a
/// sphere). Exact rationals: the true answer, touching included.
bool exact_capsules_meet(Vec3<double> a0, Vec3<double> a1, double ra, Vec3<double> b0, Vec3<double> b1, double rb);

/// Does a capsule's surface meet triangle t (some point of it within r of segment [a, b], and a
/// vertex not nearer than r), for these double values? Exact rationals, as exact_capsules_meet.
bool exact_capsule_meets_triangle(Vec3<double> a, Vec3<double> b, double r, const Triangle<double>& t);

}  // namespace collide
