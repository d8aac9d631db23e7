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

}  // namespace collide
