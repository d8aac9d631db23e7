#pragma once
// Convex polytopes: a closed triangle mesh that bounds a convex solid, checked with CGAL's exact
// orientation predicate, and the data the polytope tests read (face planes, edges with their two
// faces, the triangles for distances). A polytope is its mesh exactly: tests on the polytope and
// tests on its triangles answer alike, but for rounding at touching.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

struct ConvexPolytope {
  /// An edge between two faces that are not coplanar (edges inside a flat face are left out: they
  /// add no separating axis), by its vertices and the outward unit normals of its two faces.
  struct Edge {
    uint32_t a, b;
    Vec3<double> n0, n1;
    Vec3<double> arc;  ///< n1 x n0: the normal of the edge's arc on the Gauss map
  };
  std::vector<Vec3<double>> vertices;  ///< each once
  std::vector<Vec3<double>> normals;   ///< a face's outward unit normal, one per flat face
  std::vector<double> offsets;         ///< the face's plane: dot(normal, x) = offset; inside below
  std::vector<Edge> edges;
  Mesh triangles;  ///< the surface, for distances to it
  Vec3<double> center{0, 0, 0};
  double radius = 0;  ///< every vertex within radius of center
};

/// The polytope a mesh bounds, or nothing with `why` said: the mesh must be closed (each edge of
/// exactly two triangles, shared vertices bit-identical), of a sphere's topology (V - E + F = 2),
/// with no triangle of zero area, and every vertex on the inner side of (or on) every triangle's
/// plane, decided exactly (CGAL::orientation). That is O(triangles x vertices).
std::optional<ConvexPolytope> convex_polytope_of_mesh(const Mesh& mesh, std::string& why);

/// The convex hull of the points as a closed triangle mesh, wound outward (CGAL::convex_hull_3);
/// the points must span a solid.
Mesh convex_hull_mesh(const std::vector<Vec3<double>>& points);

}  // namespace collide
