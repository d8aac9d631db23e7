#include <tiny_obj_loader.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "text_file.hpp"

namespace collide {

namespace {

// No OBJ line this long is a mesh: a face of some hundred thousand vertices at most.
constexpr std::size_t kMaxObjLine = std::size_t(1) << 22;

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    const std::size_t start = k;
    while (k < line.size() && !std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    if (k > start) out.push_back(line.substr(start, k - start));
  }
  return out;
}

// tinyobjloader reads a word where a number belongs as 0 and indexes vertices in int arithmetic:
// the text is checked first, line by line, so that each error names its line.
void check_obj_text(const std::string& path, const std::string& text) {
  std::size_t line = 0, vertices = 0;
  std::size_t far_line = 0;  // the largest positive vertex index, checked once every vertex is read
  long long far_index = 0;
  auto fail = [&](const std::string& what) { throw InputError(path + ":" + std::to_string(line) + ": " + what); };
  for (std::size_t start = 0; start < text.size();) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view content = std::string_view(text).substr(start, end - start);
    start = end + 1;
    ++line;
    const std::vector<std::string_view> w = words(content);
    if (w.empty() || w[0][0] == '#') continue;
    if (w[0] == "v") {
      if (w.size() < 4) fail("a vertex needs 3 coordinates, got " + std::to_string(w.size() - 1));
      for (std::size_t k = 1; k < 4; ++k) {  // the rest (w, a colour) is not read
        std::string_view token = w[k];
        if (token.size() > 1 && token[0] == '+' && token[1] != '-') token.remove_prefix(1);
        double value = 0;
        const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
        if (ec == std::errc::result_out_of_range) fail("vertex coordinate '" + excerpt(w[k]) + "' is out of range");
        if (ec != std::errc() || ptr != token.data() + token.size())
          fail("expected a vertex coordinate, got '" + excerpt(w[k]) + "'");
        if (!std::isfinite(value)) fail("vertex coordinate is '" + excerpt(w[k]) + "', not a finite number");
      }
      ++vertices;
    } else if (w[0] == "f") {
      for (std::size_t k = 1; k < w.size(); ++k) {
        const std::string_view token = w[k].substr(0, w[k].find('/'));
        long long index = 0;
        const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), index);
        if (ec != std::errc() || ptr != token.data() + token.size() || index == 0)
          fail("expected a vertex index (1 up, or -1 down for the last), got '" + excerpt(w[k]) + "'");
        // A negative index counts back from the last vertex read so far.
        if (index < 0 && index < -(long long)vertices)
          fail("face refers to vertex " + std::to_string(index) + " with " + std::to_string(vertices) +
               " vertices before it");
        if (index > far_index) {
          far_index = index;
          far_line = line;
        }
      }
    }
  }
  if (far_index > (long long)vertices) {
    line = far_line;
    fail("face refers to vertex " + std::to_string(far_index) + "; the file has " + std::to_string(vertices));
  }
}

Mesh read_checked_obj(const std::string& path) {
  const std::string text = detail::read_text_file(path, {.max_line = kMaxObjLine});
  check_obj_text(path, text);
  tinyobj::ObjReaderConfig config;
  config.triangulate = true;
  config.vertex_color = false;
  tinyobj::ObjReader reader;
  if (!reader.ParseFromString(text, "", config)) {
    std::string error = reader.Error();
    if (auto nl = error.find('\n'); nl != std::string::npos) error.resize(nl);
    throw InputError(path + ": not a valid OBJ file: " + (error.empty() ? "parse failed" : excerpt(error, 120)));
  }
  const auto& vertices = reader.GetAttrib().vertices;
  for (std::size_t k = 0; k < vertices.size(); ++k)
    if (!std::isfinite(vertices[k]))
      throw InputError(path + ": vertex " + std::to_string(k / 3 + 1) + " has a coordinate that is not finite");
  const std::size_t count = vertices.size() / 3;
  Mesh mesh;
  for (const auto& shape : reader.GetShapes()) {
    const auto& indices = shape.mesh.indices;
    for (std::size_t f = 0; f + 2 < indices.size(); f += 3) {
      Triangle<double> t;
      for (int k = 0; k < 3; ++k) {
        const int vi = indices[f + k].vertex_index;
        if (vi < 0 || std::size_t(vi) >= count)
          throw InputError(path + ": shape '" + excerpt(shape.name) + "' face " + std::to_string(f / 3 + 1) +
                           " refers to a missing vertex");
        const std::size_t v = std::size_t(vi);
        t.v[k] = {vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]};
      }
      mesh.push_back(t);
    }
  }
  if (mesh.empty()) throw InputError(path + ": no faces (a mesh needs at least one triangle)");
  return mesh;
}

}  // namespace

Mesh read_obj(const std::string& path) {
  return detail::out_of_memory_as_error(path, "reading its OBJ mesh", [&] { return read_checked_obj(path); });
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
