#pragma once
// Scene families of the shapes users have: sizes over decades, a terrain with objects resting on
// it, a pile under gravity on a fixed floor, dense clusters in empty space, a few big interlocked
// meshes. Each is a pure function of its options, a seed among them, and writes a scene file
// that replays it exactly. `Speed::Fast` adds the Brownian family's fast steps (0.5 of a radius a
// frame) and spin to any of them.
#include <optional>
#include <string>

#include "collide/scene_description.hpp"
#include "generators/scenes.hpp"

namespace collide {

struct MixedSizesOptions {
  std::size_t objects = 1024;
  std::size_t triangles = 24;  ///< of the sphere and torus meshes (a cube has 12)
  /// Bounding radii, log-uniform between these (in units of the base radius, 1).
  double min_size = 0.1, max_size = 10;
  double density = 0.05;  ///< fraction of the world's volume taken by the objects' bounding spheres
  Speed speed = Speed::Slow;
  uint64_t seed = 1;
  std::size_t frames = 100;
  ResponseModel response = ResponseModel::None;
};

/// Spheres, cubes and tori (a seeded third each, one mesh a shape, the size in each object's
/// scale) at seeded positions and orientations in a cube sized for the density, under Brownian
/// motion (0.02 of the base radius a frame) reflected by the cube's walls.
SceneDescription make_mixed_sizes(const MixedSizesOptions& options);

struct GroundOptions {
  std::size_t objects = 1024;               ///< the small objects; the terrain is one more, fixed, the last
  std::size_t triangles = 24;               ///< of the default sphere mesh
  std::optional<nlohmann::json> mesh_spec;  ///< another mesh, scaled to a bounding radius of 1
  std::size_t terrain_triangles = 20000;
  std::size_t bumps = 12;      ///< the terrain's hills and dips
  double relief = 0.1;         ///< the terrain's height range over the world's side
  double resting = 0.25;       ///< the fraction of the objects placed resting on the terrain
  double gap = 0.01;           ///< between a resting object's mesh and the terrain, straight down, in radii
  bool resting_fixed = false;  ///< the resting objects never move (a settled scene: most of it at rest)
  double density = 0.05;       ///< of the small objects' bounding spheres in the world's cube
  Speed speed = Speed::Slow;
  uint64_t seed = 1;
  std::size_t frames = 100;
  ResponseModel response = ResponseModel::None;
};

/// A fixed height-field terrain spanning the world's cube in x and z (heights from 0 to relief
/// times its side, y up) under N objects of bounding radius 1 at seeded positions and
/// orientations: a `resting` fraction of them `gap` above the terrain (0: touching), the rest in
/// the air above it, under Brownian motion (0.02 a frame) reflected by the cube's walls.
SceneDescription make_ground(const GroundOptions& options);

struct PileOptions {
  std::size_t objects = 1000;               ///< the pile's; the floor's tiles come after them, fixed
  std::size_t triangles = 24;               ///< of the default sphere mesh
  std::optional<nlohmann::json> mesh_spec;  ///< another mesh, scaled to a bounding radius of 1
  std::size_t layers = 0;                   ///< 0: about the cube root of the objects
  double gravity = 1e-4;                    ///< downward (-y), radii per unit time squared
  /// How deep each object sits in its neighbours and in the floor at first, in radii: it touches
  /// those beside, above and below it from the first frame on.
  double overlap = 0.02;
  Speed speed = Speed::Slow;
  uint64_t seed = 1;
  std::size_t frames = 100;
};

/// N objects of bounding radius 1, all in one seeded orientation, stacked in layers on a grid of
/// fixed cube tiles (one under each column), every neighbour touching, under gravity with the
/// elastic response: each frame the objects press on each other and on the floor, and the
/// response pushes them back, so that most contacts persist frame after frame. Walls around the
/// pile's footprint keep it together.
SceneDescription make_pile(const PileOptions& options);

struct ClustersOptions {
  std::size_t objects = 1024;
  std::size_t triangles = 24;               ///< of the default sphere mesh
  std::optional<nlohmann::json> mesh_spec;  ///< another mesh, scaled to a bounding radius of 1
  std::size_t clusters = 16;
  double cluster_density = 0.3;  ///< volume fraction of the bounding spheres within each cluster's ball
  double density = 0.005;        ///< over the whole world's cube
  Speed speed = Speed::Slow;
  uint64_t seed = 1;
  std::size_t frames = 100;
  ResponseModel response = ResponseModel::None;
};

/// `clusters` balls of objects (bounding radius 1, an equal share each, uniform in the ball) at
/// seeded centres in a cube mostly empty, under Brownian motion (0.02 a frame) reflected by its walls.
SceneDescription make_clusters(const ClustersOptions& options);

enum class BigShape { Torus, Blob, Sphere };

struct BigMeshesOptions {
  std::size_t objects = 2;
  std::size_t triangles = 100000;  ///< of each mesh
  BigShape shape = BigShape::Torus;
  std::optional<nlohmann::json> mesh_spec;  ///< instead of the shape: another mesh ({"file": ...})
  double gap = 0.01;  ///< between a pair's surfaces along the line between them, in bounding radii
  Speed speed = Speed::Slow;
  uint64_t seed = 1;
  std::size_t frames = 100;
  ResponseModel response = ResponseModel::None;
};

/// Pairs of big meshes (objects 2k and 2k + 1; an odd last one alone) on a lattice, each pair
/// seeded in orientation: two tori linked like chain links, two blobs or spheres side by side, or
/// two copies of a mesh file, `gap` apart (found by bisection with the OBB tree). The second of a
/// pair approaches the first at 2 gap over the run: the pair first touches about half way through.
SceneDescription make_big_meshes(const BigMeshesOptions& options);

}  // namespace collide
