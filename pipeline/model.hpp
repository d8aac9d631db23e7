#pragma once
// --model: objects modelled by the simplest shape they are, or are within a tolerance of, with what
// was replaced said to the user. A mesh that tiles an axis-aligned box exactly is taken as that box
// (auto and every tolerance), a small mesh that bounds a convex polytope as that polytope, both of
// which narrow `shapes` decides; a mesh within `tolerance` of a sphere
// (every point of its surface between (1 - tolerance) r and r from the centre) is taken as that
// sphere (SceneGeometry::shapes), which narrows `spheres` and `shapes` decide exactly; its misses
// and extra contacts against the mesh are the tolerance's cost.
#include <optional>
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

struct ModelChoice {
  bool enabled = false;
  double tolerance = 0;  ///< 0: only what a mesh is exactly (--model auto)
};

/// "off", "auto" or "tolerance=EPS" (EPS in [0, 1)); throws InputError naming --model otherwise.
ModelChoice parse_model(const std::string& text);
/// The choice as parse_model reads it back: "off", "auto" (tolerance 0) or "tolerance=EPS".
std::string to_string(const ModelChoice& choice);

/// How far a mesh is from the sphere about `center` through its farthest vertex: 1 minus the least
/// distance of its surface from the centre over that radius (an upper bound: each face's distance
/// by its plane). 0 would be the sphere itself; a tessellation is above 0.
double sphere_deviation(const Mesh& mesh, Vec3<double> center, double& radius);

/// The axis-aligned box (of the model frame) whose six faces the mesh's triangles tile exactly, if
/// it is one: every triangle in a face's plane, each face's area covered.
std::optional<AnalyticShape> box_of_mesh(const Mesh& mesh);

/// The largest mesh that --model takes as a convex polytope: the polytope tests are built for the
/// small polytopes the model suite measures (24 to 100 faces), and the exact convexity check costs
/// triangles x vertices.
inline constexpr std::size_t kConvexModelMost = 128;

/// Marks each mesh that is a box as that box, (a tolerance above 0) each mesh within the tolerance
/// of its bounding sphere as that sphere, and each other mesh of at most kConvexModelMost triangles
/// that bounds a convex polytope (convex_polytope_of_mesh) as that polytope; returns one line a mesh
/// replaced, saying what and why.
std::vector<std::string> model_shapes(SceneGeometry& geometry, const ModelChoice& choice);

}  // namespace collide
