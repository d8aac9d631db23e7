#pragma once
// The exact oracle: do two triangles, given by their double coordinates, intersect? Decided with
// CGAL's exact predicates (Exact_predicates_inexact_constructions_kernel), so the answer is the
// true one for those coordinates, however close they come. Degenerate triangles are tested as
// the segments or points they are (CGAL's triangle tests need proper triangles).
#include "collide/vec.hpp"

namespace collide {

bool exact_triangles_intersect(const Triangle<double>& a, const Triangle<double>& b);

}  // namespace collide
