#include "pipeline/model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "collide/bounds.hpp"
#include "collide/convex.hpp"
#include "collide/error.hpp"

namespace collide {

ModelChoice parse_model(const std::string& text) {
  if (text == "off") return {};
  if (text == "auto") return {true, 0};
  const std::string prefix = "tolerance=";
  if (text.rfind(prefix, 0) == 0) {
    char* end = nullptr;
    const double eps = std::strtod(text.c_str() + prefix.size(), &end);
    if (end != text.c_str() + prefix.size() && *end == '\0' && eps >= 0 && eps < 1) return {true, eps};
  }
  throw InputError("--model " + text + ": expected off, auto or tolerance=EPS with EPS in [0, 1)");
}

std::string to_string(const ModelChoice& choice) {
  if (!choice.enabled) return "off";
  if (choice.tolerance == 0) return "auto";
  char text[64];
  std::snprintf(text, sizeof text, "tolerance=%g", choice.tolerance);
  return text;
}

double sphere_deviation(const Mesh& mesh, Vec3<double> center, double& radius) {
  radius = 0;
  for (const Triangle<double>& t : mesh)
    for (const auto& v : t.v) {
      const Vec3<double> d = v - center;
      radius = std::max(radius, std::sqrt(dot(d, d)));
    }
  if (!(radius > 0)) return 1;
  double nearest = radius;
  for (const Triangle<double>& t : mesh) {
    const Vec3<double> n = cross(t.v[1] - t.v[0], t.v[2] - t.v[0]);
    const double length = std::sqrt(dot(n, n));
    if (!(length > 0)) continue;  // a degenerate face adds no surface
    nearest = std::min(nearest, std::fabs(dot(n, center - t.v[0])) / length);
  }
  return 1 - nearest / radius;
}

std::optional<AnalyticShape> box_of_mesh(const Mesh& mesh) {
  if (mesh.empty()) return std::nullopt;
  Vec3<double> low = mesh[0].v[0], high = low;
  for (const Triangle<double>& t : mesh)
    for (const auto& v : t.v)
      for (int k = 0; k < 3; ++k) {
        low[k] = std::min(low[k], v[k]);
        high[k] = std::max(high[k], v[k]);
      }
  for (int k = 0; k < 3; ++k)
    if (!(high[k] > low[k])) return std::nullopt;  // flat: no solid
  // Each triangle lies in one face's plane (its three vertices share that face's coordinate) and
  // the faces' triangles add up to the face's area: the triangles tile the box's surface.
  double area[6] = {0, 0, 0, 0, 0, 0};
  for (const Triangle<double>& t : mesh) {
    int face = -1;
    for (int k = 0; k < 3 && face < 0; ++k)
      for (int side = 0; side < 2 && face < 0; ++side) {
        const double plane = side ? high[k] : low[k];
        if (t.v[0][k] == plane && t.v[1][k] == plane && t.v[2][k] == plane) face = 2 * k + side;
      }
    if (face < 0) return std::nullopt;
    const Vec3<double> n = cross(t.v[1] - t.v[0], t.v[2] - t.v[0]);
    area[face] += 0.5 * std::sqrt(dot(n, n));
  }
  for (int face = 0; face < 6; ++face) {
    const int k = face / 2, u = (k + 1) % 3, w = (k + 2) % 3;
    const double expected = (high[u] - low[u]) * (high[w] - low[w]);
    if (!(std::fabs(area[face] - expected) <= 1e-12 * expected)) return std::nullopt;
  }
  AnalyticShape box;
  box.kind = AnalyticShape::Kind::Box;
  box.center = 0.5 * (low + high);
  box.half = 0.5 * (high - low);
  return box;
}

std::vector<std::string> model_shapes(SceneGeometry& geometry, const ModelChoice& choice) {
  std::vector<std::string> said;
  if (!choice.enabled) return said;
  geometry.shapes.resize(geometry.meshes.size());
  for (std::size_t m = 0; m < geometry.meshes.size(); ++m) {
    if (geometry.shapes[m].kind != AnalyticShape::Kind::Mesh || geometry.meshes[m].empty()) continue;
    if (const std::optional<AnalyticShape> box = box_of_mesh(geometry.meshes[m])) {
      geometry.shapes[m] = *box;
      char line[256];
      std::snprintf(line, sizeof line,
                    "model: mesh %zu (%zu triangles) as the box of half extents (%.6g, %.6g, %.6g) about (%.6g, "
                    "%.6g, %.6g): its triangles tile that box's six faces exactly",
                    m, geometry.meshes[m].size(), box->half.x, box->half.y, box->half.z, box->center.x, box->center.y,
                    box->center.z);
      said.emplace_back(line);
      continue;
    }
    const Vec3<double> center = bounding_sphere(geometry.meshes[m]).center;
    double radius = 0;
    const double deviation = sphere_deviation(geometry.meshes[m], center, radius);
    // A tessellation is never exactly its sphere: auto (tolerance 0) replaces none.
    if (deviation <= choice.tolerance && choice.tolerance > 0) {
      geometry.shapes[m] = {AnalyticShape::Kind::Sphere, center, radius};
      char line[256];
      std::snprintf(line, sizeof line,
                    "model: mesh %zu (%zu triangles) as the sphere of radius %.6g about (%.6g, %.6g, %.6g): its "
                    "surface lies between %.4g and 1 times that radius from the centre, within the tolerance %.3g",
                    m, geometry.meshes[m].size(), radius, center.x, center.y, center.z, 1 - deviation,
                    choice.tolerance);
      said.emplace_back(line);
      continue;
    }
    if (geometry.meshes[m].size() > kConvexModelMost) continue;
    std::string why;
    if (std::optional<ConvexPolytope> polytope = convex_polytope_of_mesh(geometry.meshes[m], why)) {
      AnalyticShape convex;
      convex.kind = AnalyticShape::Kind::Convex;
      char line[256];
      std::snprintf(line, sizeof line,
                    "model: mesh %zu (%zu triangles) as the convex polytope of %zu vertices and %zu faces: a closed "
                    "surface with every vertex on the inner side of every face's plane",
                    m, geometry.meshes[m].size(), polytope->vertices.size(), polytope->normals.size());
      convex.polytope = std::make_shared<const ConvexPolytope>(std::move(*polytope));
      geometry.shapes[m] = convex;
      said.emplace_back(line);
    }
  }
  return said;
}

}  // namespace collide
