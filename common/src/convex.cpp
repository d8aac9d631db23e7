#include "collide/convex.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/convex_hull_3.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <tuple>

namespace collide {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;

Point point(Vec3<double> v) { return {v.x, v.y, v.z}; }

std::tuple<double, double, double> key(Vec3<double> v) { return {v.x, v.y, v.z}; }

uint32_t find(std::vector<uint32_t>& parent, uint32_t i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

std::optional<ConvexPolytope> convex_polytope_of_mesh(const Mesh& mesh, std::string& why) {
  if (mesh.size() < 4) {
    why = "fewer than 4 triangles bound no solid";
    return std::nullopt;
  }
  ConvexPolytope p;
  std::map<std::tuple<double, double, double>, uint32_t> index;
  std::vector<std::array<uint32_t, 3>> faces;
  for (const Triangle<double>& t : mesh) {
    std::array<uint32_t, 3> f;
    for (int k = 0; k < 3; ++k) {
      auto [it, fresh] = index.emplace(key(t.v[k]), uint32_t(p.vertices.size()));
      if (fresh) p.vertices.push_back(t.v[k]);
      f[k] = it->second;
    }
    if (CGAL::collinear(point(t.v[0]), point(t.v[1]), point(t.v[2]))) {
      why = "a triangle of zero area";
      return std::nullopt;
    }
    faces.push_back(f);
  }
  // Each undirected edge bounds exactly two triangles: a closed surface.
  std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> edge_faces;
  for (uint32_t f = 0; f < faces.size(); ++f)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = faces[f][k], b = faces[f][(k + 1) % 3];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  for (const auto& [edge, of] : edge_faces)
    if (of.size() != 2) {
      why = "an edge of " + std::to_string(of.size()) + " triangles (a closed surface has 2 on each)";
      return std::nullopt;
    }
  if (long(p.vertices.size()) - long(edge_faces.size()) + long(faces.size()) != 2) {
    why = "not of a sphere's topology (V - E + F != 2)";
    return std::nullopt;
  }
  // Every vertex on one side of each triangle's plane, exactly; that side is the inside, and it
  // orients the triangle's normal outward.
  std::vector<int> outward(faces.size());
  for (uint32_t f = 0; f < faces.size(); ++f) {
    const Point a = point(p.vertices[faces[f][0]]), b = point(p.vertices[faces[f][1]]),
                c = point(p.vertices[faces[f][2]]);
    int side = 0;
    for (const Vec3<double>& v : p.vertices) {
      const CGAL::Orientation o = CGAL::orientation(a, b, c, point(v));
      if (o == CGAL::COPLANAR) continue;
      const int s = o == CGAL::POSITIVE ? 1 : -1;
      if (side == 0) side = s;
      if (s != side) {
        why = "a vertex on the outer side of a face's plane (not convex)";
        return std::nullopt;
      }
    }
    if (side == 0) {
      why = "every vertex in one plane (no solid)";
      return std::nullopt;
    }
    outward[f] = -side;  // POSITIVE: on the side that (b - a) x (c - a) points to, the inside
  }
  // Coplanar neighbours make one flat face: one normal for it, and no edge between them.
  std::vector<uint32_t> parent(faces.size());
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<std::pair<std::pair<uint32_t, uint32_t>, std::array<uint32_t, 2>>> sharp;
  for (const auto& [edge, of] : edge_faces) {
    const std::array<uint32_t, 3>& g = faces[of[1]];
    const uint32_t opposite = g[0] != edge.first && g[0] != edge.second   ? g[0]
                              : g[1] != edge.first && g[1] != edge.second ? g[1]
                                                                          : g[2];
    const std::array<uint32_t, 3>& f = faces[of[0]];
    if (CGAL::orientation(point(p.vertices[f[0]]), point(p.vertices[f[1]]), point(p.vertices[f[2]]),
                          point(p.vertices[opposite])) == CGAL::COPLANAR)
      parent[find(parent, of[0])] = find(parent, of[1]);
    else sharp.push_back({edge, {of[0], of[1]}});
  }
  // Each flat face's normal from its largest triangle, which rounds least, and its plane through
  // the farthest of its vertices along it, so that rounding leaves none of them outside.
  std::vector<Vec3<double>> group_normal(faces.size());
  std::vector<double> group_area(faces.size(), -1), group_offset(faces.size(), -1e300);
  for (uint32_t f = 0; f < faces.size(); ++f) {
    const Vec3<double> a = p.vertices[faces[f][0]];
    const Vec3<double> n = cross(p.vertices[faces[f][1]] - a, p.vertices[faces[f][2]] - a);
    const double area = std::sqrt(dot(n, n));
    const uint32_t g = find(parent, f);
    if (area > group_area[g]) {
      group_area[g] = area;
      group_normal[g] = (double(outward[f]) / area) * n;
    }
  }
  for (uint32_t f = 0; f < faces.size(); ++f) {
    const uint32_t g = find(parent, f);
    for (uint32_t v : faces[f]) group_offset[g] = std::max(group_offset[g], dot(group_normal[g], p.vertices[v]));
  }
  for (uint32_t f = 0; f < faces.size(); ++f)
    if (find(parent, f) == f) {
      p.normals.push_back(group_normal[f]);
      p.offsets.push_back(group_offset[f]);
    }
  for (const auto& [edge, of] : sharp) {
    const Vec3<double> n0 = group_normal[find(parent, of[0])], n1 = group_normal[find(parent, of[1])];
    p.edges.push_back({edge.first, edge.second, n0, n1, cross(n1, n0)});
  }
  p.triangles = mesh;
  Vec3<double> lo = p.vertices[0], hi = lo;
  for (const Vec3<double>& v : p.vertices)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], v[k]);
      hi[k] = std::max(hi[k], v[k]);
    }
  p.center = 0.5 * (lo + hi);
  for (const Vec3<double>& v : p.vertices) p.radius = std::max(p.radius, std::sqrt(dot(v - p.center, v - p.center)));
  p.radius *= 1 + 1e-12;  // rounding of the square root never leaves a vertex outside
  return p;
}

Mesh convex_hull_mesh(const std::vector<Vec3<double>>& points) {
  std::vector<Point> in;
  in.reserve(points.size());
  for (const Vec3<double>& v : points) in.push_back(point(v));
  CGAL::Surface_mesh<Point> hull;
  CGAL::convex_hull_3(in.begin(), in.end(), hull);
  Mesh mesh;
  for (auto f : hull.faces()) {
    Triangle<double> t;
    int k = 0;
    for (auto v : CGAL::vertices_around_face(hull.halfedge(f), hull)) {
      const Point& q = hull.point(v);
      if (k < 3) t.v[k] = {q.x(), q.y(), q.z()};
      ++k;
    }
    if (k == 3) mesh.push_back(t);
  }
  return mesh;
}

}  // namespace collide
