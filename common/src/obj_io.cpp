#include <tiny_obj_loader.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>

#include "collide/error.hpp"
#include "collide/io.hpp"

namespace collide {

Mesh read_obj(const std::string& path) {
  {
    std::ifstream probe(path);
    if (!probe) throw InputError(path + ": cannot open: " + std::strerror(errno));
  }
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) {
    std::string error = reader.Error();
    if (auto nl = error.find('\n'); nl != std::string::npos) error.resize(nl);
    throw InputError(path + ": not a valid OBJ file: " + (error.empty() ? "parse failed" : error));
  }
  const auto& vertices = reader.GetAttrib().vertices;
  for (std::size_t k = 0; k < vertices.size(); ++k)
    if (!std::isfinite(vertices[k]))
      throw InputError(path + ": vertex " + std::to_string(k / 3 + 1) + " has a coordinate that is not finite");
  Mesh mesh;
  for (const auto& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    for (std::size_t f = 0; f + 2 < indices.size(); f += 3) {
      Triangle<double> t;
      for (int k = 0; k < 3; ++k) {
        const int vi = indices[f + k].vertex_index;
        if (vi < 0 || std::size_t(3 * vi + 2) >= vertices.size())
          throw InputError(path + ": shape '" + shape.name + "' face " + std::to_string(f / 3 + 1) +
                           " refers to a missing vertex");
        t.v[k] = {vertices[3 * vi], vertices[3 * vi + 1], vertices[3 * vi + 2]};
      }
      mesh.push_back(t);
    }
  }
  if (mesh.empty()) throw InputError(path + ": no faces (a mesh needs at least one triangle)");
  return mesh;
}

void write_obj(const std::string& path, const Mesh& mesh) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
  out << std::setprecision(17) << "# written by collide\n";
  for (const auto& t : mesh)
    for (const auto& v : t.v) out << "v " << v.x << ' ' << v.y << ' ' << v.z << "\n";
  for (std::size_t f = 0; f < mesh.size(); ++f)
    out << "f " << 3 * f + 1 << ' ' << 3 * f + 2 << ' ' << 3 * f + 3 << "\n";
  out.close();
  if (!out) throw InputError(path + ": write failed");
}

}  // namespace collide
