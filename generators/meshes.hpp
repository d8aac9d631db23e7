#pragma once
// Mesh generators, and the resolver that turns a scene file's mesh spec into a mesh.
#include <nlohmann/json.hpp>
#include <string>

#include "collide/scene.hpp"

namespace collide {

/// A UV sphere with its poles on the y axis and about `triangles` triangles (8 gives an octahedron).
Mesh make_uv_sphere(std::size_t triangles, double radius);
/// An axis-aligned cube of 12 triangles.
Mesh make_cube(double half_side);
/// A torus about the y axis, with about `triangles` triangles.
Mesh make_torus(std::size_t triangles, double major_radius, double minor_radius);
/// A star-shaped, non-convex blob: a UV sphere whose vertices are pushed in and out by seeded noise.
Mesh make_blob(std::size_t triangles, double radius, double roughness, uint64_t seed);

/// {"generator": "sphere"|"cube"|"torus"|"blob", ...} or {"file": "x.obj"|"x.inp"}; throws InputError
/// naming `where` on a bad spec.
Mesh mesh_from_spec(const nlohmann::json& spec, const std::string& where, const std::string& base_dir);

/// The spec of a generated mesh, as mesh_from_spec reads it.
nlohmann::json sphere_spec(std::size_t triangles, double radius);

}  // namespace collide
