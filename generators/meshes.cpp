#include "meshes.hpp"

#include <cmath>
#include <filesystem>
#include <numbers>

#include "collide/convex.hpp"
#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/random.hpp"
#include "collide/scene_description.hpp"

namespace collide {
namespace {

using std::numbers::pi;

// Stacks and slices whose triangle count 2 * slices * (stacks - 1) is closest to the request,
// preferring slices near twice the stacks (round-looking cells).
std::pair<std::size_t, std::size_t> sphere_grid(std::size_t triangles) {
  std::size_t best_stacks = 2, best_slices = 4;
  double best_cost = 1e300;
  for (std::size_t stacks = 2; stacks <= 2048; ++stacks) {
    const double ideal_slices = double(triangles) / (2.0 * double(stacks - 1));
    if (ideal_slices < 3) break;
    for (std::size_t slices : {std::size_t(std::floor(ideal_slices)), std::size_t(std::ceil(ideal_slices))}) {
      if (slices < 3) continue;
      const double miss = std::fabs(double(2 * slices * (stacks - 1)) - double(triangles));
      const double cost = miss * 1000 + std::fabs(double(slices) - 2.0 * double(stacks));
      if (cost < best_cost) {
        best_cost = cost;
        best_stacks = stacks;
        best_slices = slices;
      }
    }
  }
  return {best_stacks, best_slices};
}

// A sphere-topology grid with radius given by `radius_at(unit direction)`.
template <class Radius>
Mesh radial_sphere(std::size_t triangles, Radius radius_at) {
  const auto [stacks, slices] = sphere_grid(triangles);
  auto vertex = [&](std::size_t stack, std::size_t slice) {
    const double theta = pi * double(stack) / double(stacks);  // 0 at the +y pole
    const double phi = 2 * pi * double(slice % slices) / double(slices);
    const Vec3<double> dir{std::sin(theta) * std::cos(phi), std::cos(theta), std::sin(theta) * std::sin(phi)};
    if (stack == 0) return radius_at(Vec3<double>{0, 1, 0}) * Vec3<double>{0, 1, 0};
    if (stack == stacks) return radius_at(Vec3<double>{0, -1, 0}) * Vec3<double>{0, -1, 0};
    return radius_at(dir) * dir;
  };
  Mesh mesh;
  for (std::size_t stack = 0; stack < stacks; ++stack)
    for (std::size_t slice = 0; slice < slices; ++slice) {
      const Vec3<double> a = vertex(stack, slice), b = vertex(stack, slice + 1);
      const Vec3<double> c = vertex(stack + 1, slice), d = vertex(stack + 1, slice + 1);
      if (stack == 0) {
        mesh.push_back({{a, d, c}});  // a == b: the top pole
      } else if (stack + 1 == stacks) {
        mesh.push_back({{a, b, c}});  // c == d: the bottom pole
      } else {
        mesh.push_back({{a, b, d}});
        mesh.push_back({{a, d, c}});
      }
    }
  return mesh;
}

void require_positive(double v, const std::string& where) {
  if (!(v > 0) || !std::isfinite(v)) throw InputError(where + ": must be a positive number");
}

// A mesh spec's optional members, each error naming the member.
struct SpecReader {
  const nlohmann::json& spec;
  const std::string& where;
  double number_or(const char* key, double fallback) const {
    auto it = spec.find(key);
    return it == spec.end() ? fallback : json_number(*it, where + "." + key);
  }
  uint64_t count_or(const char* key, uint64_t fallback) const {
    auto it = spec.find(key);
    if (it == spec.end()) return fallback;
    if (!it->is_number_integer() || (!it->is_number_unsigned() && it->get<int64_t>() < 0))
      throw InputError(where + "." + key + ": expected a non-negative integer, got " + json_excerpt(*it));
    return it->get<uint64_t>();
  }
  std::size_t triangles(double fallback) const {
    const double t = number_or("triangles", fallback);
    if (t < 1 || t > double(kMostSpecTriangles) || t != std::floor(t))
      throw InputError(where + ".triangles: expected an integer from 1 to 1e8");
    return std::size_t(t);
  }
};

}  // namespace

Mesh make_uv_sphere(std::size_t triangles, double radius) {
  return radial_sphere(triangles, [radius](Vec3<double>) { return radius; });
}

Mesh make_capsule(std::size_t triangles, double radius, double half_length) {
  // 4 * slices * bands triangles (bands latitude bands a hemisphere), slices about 4 * bands.
  const std::size_t bands = std::max<std::size_t>(1, std::size_t(std::lround(std::sqrt(double(triangles) / 16.0))));
  const std::size_t slices = std::max<std::size_t>(3,
                                                   std::size_t(std::lround(double(triangles) / (4.0 * double(bands)))));
  // Rows from the +y pole: the top hemisphere's (0 to bands, the last its equator at +h), then the
  // bottom one's (its equator at -h to its pole); the band between the two equators is the cylinder.
  const std::size_t rows = 2 * bands + 2;
  auto vertex = [&](std::size_t row, std::size_t slice) {
    const bool top = row <= bands;
    const double theta = pi * double(top ? row : row - 1) / double(2 * bands);
    const double phi = 2 * pi * double(slice % slices) / double(slices);
    const double y = (top ? half_length : -half_length) + radius * std::cos(theta);
    if (row == 0 || row + 1 == rows) return Vec3<double>{0, y, 0};
    return Vec3<double>{radius * std::sin(theta) * std::cos(phi), y, radius * std::sin(theta) * std::sin(phi)};
  };
  Mesh mesh;
  for (std::size_t row = 0; row + 1 < rows; ++row)
    for (std::size_t slice = 0; slice < slices; ++slice) {
      const Vec3<double> a = vertex(row, slice), b = vertex(row, slice + 1);
      const Vec3<double> c = vertex(row + 1, slice), d = vertex(row + 1, slice + 1);
      if (row == 0) {
        mesh.push_back({{a, d, c}});  // a == b: the top pole
      } else if (row + 2 == rows) {
        mesh.push_back({{a, b, c}});  // c == d: the bottom pole
      } else {
        mesh.push_back({{a, b, d}});
        mesh.push_back({{a, d, c}});
      }
    }
  return mesh;
}

Mesh make_polytope(std::size_t triangles, double radius, uint64_t seed) {
  // A simplicial hull of V points has 2V - 4 triangles; points on a sphere are all on the hull.
  const std::size_t points = std::max<std::size_t>(4, (triangles + 4) / 2);
  std::vector<Vec3<double>> on_sphere;
  for (std::size_t i = 0; i < points; ++i) {
    const Vec3<double> d{normal(seed, 200 + i, 0), normal(seed, 200 + i, 2), normal(seed, 200 + i, 4)};
    on_sphere.push_back((radius / std::sqrt(dot(d, d))) * d);
  }
  return convex_hull_mesh(on_sphere);
}

Mesh make_cube(double h) {
  const Vec3<double> v[8] = {{-h, -h, -h}, {h, -h, -h}, {h, h, -h}, {-h, h, -h},
                             {-h, -h, h},  {h, -h, h},  {h, h, h},  {-h, h, h}};
  const int faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  Mesh mesh;
  for (const auto& f : faces) {
    mesh.push_back({{v[f[0]], v[f[1]], v[f[2]]}});
    mesh.push_back({{v[f[0]], v[f[2]], v[f[3]]}});
  }
  return mesh;
}

Mesh make_torus(std::size_t triangles, double major_radius, double minor_radius) {
  // 2 * around * across triangles, around about 2.5 times across for even cells.
  const std::size_t across = std::max<std::size_t>(3, std::size_t(std::lround(std::sqrt(double(triangles) / 5.0))));
  const std::size_t around =
      std::max<std::size_t>(3, std::size_t(std::lround(double(triangles) / (2.0 * double(across)))));
  auto vertex = [&](std::size_t u, std::size_t v) {
    const double a = 2 * pi * double(u % around) / double(around), b = 2 * pi * double(v % across) / double(across);
    const double r = major_radius + minor_radius * std::cos(b);
    return Vec3<double>{r * std::cos(a), minor_radius * std::sin(b), r * std::sin(a)};
  };
  Mesh mesh;
  for (std::size_t u = 0; u < around; ++u)
    for (std::size_t v = 0; v < across; ++v) {
      mesh.push_back({{vertex(u, v), vertex(u + 1, v), vertex(u + 1, v + 1)}});
      mesh.push_back({{vertex(u, v), vertex(u + 1, v + 1), vertex(u, v + 1)}});
    }
  return mesh;
}

Mesh make_blob(std::size_t triangles, double radius, double roughness, uint64_t seed) {
  // Noise from a few random lobes, a smooth function of direction, so the surface stays closed.
  Vec3<double> lobes[6];
  for (int k = 0; k < 6; ++k) {
    Vec3<double> d{normal(seed, 100 + k, 0), normal(seed, 100 + k, 2), normal(seed, 100 + k, 4)};
    lobes[k] = (1.0 / std::sqrt(dot(d, d))) * d;
  }
  return radial_sphere(triangles, [&](Vec3<double> dir) {
    double bump = 0;
    for (int k = 0; k < 6; ++k) bump += std::pow(std::max(0.0, dot(dir, lobes[k])), 4) * (k % 2 ? -1 : 1);
    return radius * (1 + roughness * bump);
  });
}

HeightField make_height_field(std::size_t triangles, double size_x, double size_z, double height, std::size_t bumps,
                              uint64_t seed) {
  HeightField f;
  f.size_x = size_x;
  f.size_z = size_z;
  // The grid whose 2 nx nz is closest to the request, then whose cells are closest to square.
  const double cells = std::max(1.0, double(triangles) / 2.0);
  const double ideal_nx = std::sqrt(cells * size_x / size_z);
  double best = 1e300;
  for (std::size_t nx = std::max<std::size_t>(1, std::size_t(ideal_nx / 4)); double(nx) <= 4 * ideal_nx + 1; ++nx)
    for (std::size_t nz : {std::size_t(std::floor(cells / double(nx))), std::size_t(std::ceil(cells / double(nx)))}) {
      if (nz == 0) continue;
      const double miss = std::fabs(2.0 * double(nx) * double(nz) - double(triangles));
      const double cost = miss * 1000 + std::fabs(std::log(double(nx) / double(nz) * size_z / size_x));
      if (cost < best) {
        best = cost;
        f.nx = nx;
        f.nz = nz;
      }
    }
  // Hills and dips of seeded centres and widths from a tenth to a third of the shorter side: smooth
  // at any resolution, the same surface for every triangle count.
  struct Bump {
    double x, z, inverse_two_w2, amplitude;
  };
  std::vector<Bump> shape;
  const double side = std::min(size_x, size_z);
  for (std::size_t k = 0; k < bumps; ++k) {
    const uint64_t stream = 200 + k;
    const double w = side * (0.1 + 0.23 * uniform(seed, stream, 2));
    shape.push_back({size_x * uniform(seed, stream, 0), size_z * uniform(seed, stream, 1), 1.0 / (2 * w * w),
                     (k % 3 == 2 ? -1.0 : 1.0) * (0.5 + 0.5 * uniform(seed, stream, 3))});
  }
  f.heights.resize((f.nx + 1) * (f.nz + 1));
  double lo = 1e300, hi = -1e300;
  for (std::size_t j = 0; j <= f.nz; ++j)
    for (std::size_t i = 0; i <= f.nx; ++i) {
      const double x = size_x * double(i) / double(f.nx), z = size_z * double(j) / double(f.nz);
      double h = 0;
      for (const Bump& b : shape)
        h += b.amplitude * std::exp(-((x - b.x) * (x - b.x) + (z - b.z) * (z - b.z)) * b.inverse_two_w2);
      f.heights[j * (f.nx + 1) + i] = h;
      lo = std::min(lo, h);
      hi = std::max(hi, h);
    }
  for (double& h : f.heights) h = hi > lo ? height * (h - lo) / (hi - lo) : 0.0;
  return f;
}

double HeightField::highest_near(double x, double z, double r) const {
  const auto cell = [](double at, double size, std::size_t n) {
    return std::min<double>(double(n), std::max(0.0, std::floor(at / size * double(n))));
  };
  const auto i0 = std::size_t(cell(x - r, size_x, nx)),
             i1 = std::size_t(std::min<double>(double(nx), cell(x + r, size_x, nx) + 1));
  const auto j0 = std::size_t(cell(z - r, size_z, nz)),
             j1 = std::size_t(std::min<double>(double(nz), cell(z + r, size_z, nz) + 1));
  double highest = -1e300;
  for (std::size_t j = j0; j <= j1; ++j)
    for (std::size_t i = i0; i <= i1; ++i) highest = std::max(highest, at(i, j));
  return highest;
}

Mesh make_terrain(const HeightField& f) {
  auto vertex = [&](std::size_t i, std::size_t j) {
    return Vec3<double>{f.size_x * double(i) / double(f.nx), f.at(i, j), f.size_z * double(j) / double(f.nz)};
  };
  Mesh mesh;
  mesh.reserve(2 * f.nx * f.nz);
  for (std::size_t j = 0; j < f.nz; ++j)
    for (std::size_t i = 0; i < f.nx; ++i) {
      const Vec3<double> a = vertex(i, j), b = vertex(i + 1, j), c = vertex(i + 1, j + 1), d = vertex(i, j + 1);
      mesh.push_back({{a, d, c}});  // counter-clockwise seen from above
      mesh.push_back({{a, c, b}});
    }
  return mesh;
}

nlohmann::json sphere_spec(std::size_t triangles, double radius, bool analytic) {
  nlohmann::json spec{{"generator", "sphere"}, {"triangles", triangles}, {"radius", radius}};
  if (analytic) spec["shape"] = "sphere";
  return spec;
}

nlohmann::json terrain_spec(std::size_t triangles, double size_x, double size_z, double height, std::size_t bumps,
                            uint64_t seed) {
  return {{"generator", "terrain"}, {"triangles", triangles}, {"size", {size_x, size_z}},
          {"height", height},       {"bumps", bumps},         {"seed", seed}};
}

HeightField height_field_from_spec(const nlohmann::json& spec, const std::string& where) {
  const SpecReader read{spec, where};
  double size[2] = {100, 100};
  if (auto it = spec.find("size"); it != spec.end()) {
    if (!it->is_array() || it->size() != 2) throw InputError(where + ".size: expected [x, z]");
    for (int k = 0; k < 2; ++k) {
      size[k] = json_number((*it)[k], where + ".size[" + std::to_string(k) + "]");
      require_positive(size[k], where + ".size[" + std::to_string(k) + "]");
    }
  }
  const double height = read.number_or("height", 10);
  if (!(height >= 0) || !std::isfinite(height)) throw InputError(where + ".height: must not be negative");
  return make_height_field(read.triangles(20000), size[0], size[1], height, read.count_or("bumps", 12),
                           read.count_or("seed", 1));
}

Mesh mesh_from_spec(const nlohmann::json& spec, const std::string& where, const std::string& base_dir) {
  const SpecReader read{spec, where};
  analytic_shape_of_spec(spec, where);  // a bad "shape", or one on another mesh, fails here
  auto number_or = [&](const char* key, double fallback) { return read.number_or(key, fallback); };
  auto triangles = [&](double fallback) { return read.triangles(fallback); };
  if (auto file = spec.find("file"); file != spec.end()) {
    require_known_keys(spec, {"file", "shape"}, where);
    if (!file->is_string()) throw InputError(where + ".file: expected a file name");
    std::filesystem::path path = file->get<std::string>();
    if (path.is_relative() && !base_dir.empty()) path = std::filesystem::path(base_dir) / path;
    if (path.extension() == ".obj") return read_obj(path.string());
    const auto blocks = read_vcollide_meshes(path.string());
    if (blocks.size() != 1)
      throw InputError(where + ": " + path.string() + " holds " + std::to_string(blocks.size()) +
                       " mesh blocks; a mesh spec takes a file of one");
    return blocks.front();
  }
  auto generator = spec.find("generator");
  if (generator == spec.end() || !generator->is_string())
    throw InputError(where +
                     ": expected \"file\" or \"generator\" (sphere, capsule, polytope, cube, torus, blob, terrain)");
  const std::string kind = generator->get<std::string>();
  // Each generator takes its own keys beside "generator" and "shape"; any other is an error.
  if (kind == "sphere") {
    require_known_keys(spec, {"generator", "shape", "triangles", "radius"}, where);
    const double r = number_or("radius", 1);
    require_positive(r, where + ".radius");
    return make_uv_sphere(triangles(24), r);
  }
  if (kind == "capsule") {
    require_known_keys(spec, {"generator", "shape", "triangles", "radius", "half_length"}, where);
    const CapsuleSize size = capsule_size_of_spec(spec, where);
    return make_capsule(triangles(48), size.radius, size.half_length);
  }
  if (kind == "polytope") {
    require_known_keys(spec, {"generator", "shape", "triangles", "radius", "seed", "vertices", "faces"}, where);
    auto vertices = spec.find("vertices");
    if (vertices == spec.end()) {
      const double r = number_or("radius", 1);
      require_positive(r, where + ".radius");
      return make_polytope(triangles(24), r, read.count_or("seed", 1));
    }
    // Given: vertices, and faces as polygons of vertex indices (each a fan of triangles).
    if (!vertices->is_array() || vertices->size() < 4)
      throw InputError(where + ".vertices: expected at least 4 points [x, y, z]");
    std::vector<Vec3<double>> points;
    for (std::size_t i = 0; i < vertices->size(); ++i)
      points.push_back(json_vec3((*vertices)[i], where + ".vertices[" + std::to_string(i) + "]"));
    auto faces = spec.find("faces");
    if (faces == spec.end() || !faces->is_array() || faces->empty())
      throw InputError(where + ": a polytope of given vertices needs \"faces\", arrays of vertex indices");
    Mesh mesh;
    for (std::size_t f = 0; f < faces->size(); ++f) {
      const std::string at = where + ".faces[" + std::to_string(f) + "]";
      const nlohmann::json& face = (*faces)[f];
      if (!face.is_array() || face.size() < 3) throw InputError(at + ": expected at least 3 vertex indices");
      std::vector<Vec3<double>> corner;
      for (const nlohmann::json& i : face) {
        if (!i.is_number_integer() || i.get<int64_t>() < 0 || i.get<uint64_t>() >= points.size())
          throw InputError(at + ": " + json_excerpt(i) + " is no vertex index (0 to " +
                           std::to_string(points.size() - 1) + ")");
        corner.push_back(points[i.get<std::size_t>()]);
      }
      for (std::size_t k = 1; k + 1 < corner.size(); ++k) mesh.push_back({{corner[0], corner[k], corner[k + 1]}});
    }
    return mesh;
  }
  if (kind == "cube") {
    require_known_keys(spec, {"generator", "shape", "half_side"}, where);
    const double h = number_or("half_side", 1);
    require_positive(h, where + ".half_side");
    return make_cube(h);
  }
  if (kind == "torus") {
    require_known_keys(spec, {"generator", "shape", "triangles", "major_radius", "minor_radius"}, where);
    const double major = number_or("major_radius", 1), minor = number_or("minor_radius", 0.3);
    require_positive(major, where + ".major_radius");
    require_positive(minor, where + ".minor_radius");
    return make_torus(triangles(200), major, minor);
  }
  if (kind == "blob") {
    require_known_keys(spec, {"generator", "shape", "triangles", "radius", "roughness", "seed"}, where);
    const double r = number_or("radius", 1), rough = number_or("roughness", 0.4);
    require_positive(r, where + ".radius");
    if (rough < 0 || rough >= 1) throw InputError(where + ".roughness: expected a number in [0, 1)");
    return make_blob(triangles(200), r, rough, uint64_t(number_or("seed", 1)));
  }
  if (kind == "terrain") {
    require_known_keys(spec, {"generator", "shape", "triangles", "size", "height", "bumps", "seed"}, where);
    return make_terrain(height_field_from_spec(spec, where));
  }
  throw InputError(where + ".generator: '" + excerpt(kind) +
                   "' is not a mesh generator (sphere, capsule, polytope, cube, torus, blob, terrain)");
}

}  // namespace collide
