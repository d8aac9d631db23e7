#include "pipeline/model.hpp"

#include <cmath>
#include <cstdio>

#include "collide/bounds.hpp"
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

std::vector<std::string> model_shapes(SceneGeometry& geometry, const ModelChoice& choice) {
  std::vector<std::string> said;
  if (!choice.enabled) return said;
  geometry.shapes.resize(geometry.meshes.size());
  for (std::size_t m = 0; m < geometry.meshes.size(); ++m) {
    if (geometry.shapes[m].kind != AnalyticShape::Kind::Mesh || geometry.meshes[m].empty()) continue;
    const Vec3<double> center = bounding_sphere(geometry.meshes[m]).center;
    double radius = 0;
    const double deviation = sphere_deviation(geometry.meshes[m], center, radius);
    // A tessellation is never exactly its sphere: auto (tolerance 0) replaces none.
    if (!(deviation <= choice.tolerance) || choice.tolerance == 0) continue;
    geometry.shapes[m] = {AnalyticShape::Kind::Sphere, center, radius};
    char line[256];
    std::snprintf(line, sizeof line,
                  "model: mesh %zu (%zu triangles) as the sphere of radius %.6g about (%.6g, %.6g, %.6g): its "
                  "surface lies between %.4g and 1 times that radius from the centre, within the tolerance %.3g",
                  m, geometry.meshes[m].size(), radius, center.x, center.y, center.z, 1 - deviation, choice.tolerance);
    said.emplace_back(line);
  }
  return said;
}

}  // namespace collide
