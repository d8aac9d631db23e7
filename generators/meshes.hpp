#pragma once
// Mesh generators, and the resolver that turns a scene file's mesh spec into a mesh.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

/// The most triangles a generated mesh's spec may ask for ("triangles": 1 to 1e8).
inline constexpr std::size_t kMostSpecTriangles = 100'000'000;

/// A UV sphere with its poles on the y axis and about `triangles` triangles (8 gives an octahedron).
Mesh make_uv_sphere(std::size_t triangles, double radius);
/// A capsule about the y axis (the points within `radius` of (0, -half_length, 0) to (0,
/// half_length, 0)) of about `triangles` triangles, its vertices on the surface: two UV hemispheres
/// and the cylinder between them.
Mesh make_capsule(std::size_t triangles, double radius, double half_length);
/// A random convex polytope of about `triangles` triangular faces: the convex hull of seeded points
/// on the sphere of `radius` about the origin.
Mesh make_polytope(std::size_t triangles, double radius, uint64_t seed);
/// An axis-aligned cube of 12 triangles.
Mesh make_cube(double half_side);
/// A torus about the y axis, with about `triangles` triangles.
Mesh make_torus(std::size_t triangles, double major_radius, double minor_radius);
/// A star-shaped, non-convex blob: a UV sphere whose vertices are pushed in and out by seeded noise.
Mesh make_blob(std::size_t triangles, double radius, double roughness, uint64_t seed);

/// A terrain's heights on a grid of nx by nz cells over [0, size_x] x [0, size_z] (x and z; y is
/// up): seeded Gaussian hills and dips, scaled to span [0, height] (flat at 0 without bumps).
struct HeightField {
  std::size_t nx = 1, nz = 1;  ///< cells along x and z
  double size_x = 1, size_z = 1;
  std::vector<double> heights;  ///< (nx + 1) * (nz + 1) vertex heights, x fastest
  double at(std::size_t i, std::size_t j) const { return heights[j * (nx + 1) + i]; }
  /// The highest vertex of the cells that meet the square [x - r, x + r] x [z - r, z + r]: no
  /// point of the surface above the square is higher.
  double highest_near(double x, double z, double r) const;
};

/// nx * nz cells, two triangles each, as close to `triangles` as the grid allows, cells about square.
HeightField make_height_field(std::size_t triangles, double size_x, double size_z, double height, std::size_t bumps,
                              uint64_t seed);
/// The height field's surface: two triangles a cell, in world coordinates (an object at the origin).
Mesh make_terrain(const HeightField& field);

/// {"generator": "sphere"|"capsule"|"polytope"|"cube"|"torus"|"blob"|"terrain", ...} or {"file": "x.obj"|"x.inp"}; a
/// sphere's optional "shape": "sphere" keeps its tessellation; throws InputError naming `where` on a
/// bad spec.
Mesh mesh_from_spec(const nlohmann::json& spec, const std::string& where, const std::string& base_dir);

/// The spec of a generated mesh, as mesh_from_spec reads it. `analytic`: "shape": "sphere", the
/// mesh an exact sphere's tessellation (analytic_shape_of_spec).
nlohmann::json sphere_spec(std::size_t triangles, double radius, bool analytic = false);
nlohmann::json terrain_spec(std::size_t triangles, double size_x, double size_z, double height, std::size_t bumps,
                            uint64_t seed);
/// The height field a terrain spec describes (mesh_from_spec's terrain is its make_terrain).
HeightField height_field_from_spec(const nlohmann::json& spec, const std::string& where);

}  // namespace collide
