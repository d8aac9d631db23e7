#pragma once
// Scene generators: the earlier CUDA port's correctness and benchmark scenes.
#include <optional>
#include <string>

#include "collide/scene_description.hpp"

namespace collide {

/// The earlier CUDA port's correctness case: two spheres with the same x and z and different y move toward
/// each other; their poles meet between frames 45 and 46 of 100, in the middle of the path.
SceneDescription make_two_spheres(std::size_t triangles = 200, std::size_t frames = 100,
                                  ResponseModel response = ResponseModel::Elastic);

/// `pairs` pairs of spheres on a lattice, each pair approaching along x from a seeded distance,
/// so that pairs first touch at different frames (between 25 and 45).
SceneDescription make_sphere_pairs(std::size_t pairs = 512, std::size_t triangles = 80, std::size_t frames = 100,
                                   uint64_t seed = 1, ResponseModel response = ResponseModel::Elastic);

/// A uniformly distributed rotation, a pure function of (seed, stream).
Mat3<double> random_rotation(uint64_t seed, uint64_t stream);

enum class Speed { Slow, Fast };

struct BrownianOptions {
  std::size_t objects = 1024;
  std::size_t triangles = 24;  ///< of the default sphere mesh
  /// Another mesh ({"generator": ...} or {"file": ...}), scaled so its bounding sphere has radius 1.
  std::optional<nlohmann::json> mesh_spec;
  Speed speed = Speed::Slow;
  double density = 0.05;  ///< fraction of the world's volume taken by the objects' bounding spheres
  uint64_t seed = 1;
  std::size_t frames = 100;
  ResponseModel response = ResponseModel::None;
  /// The spheres' spec says "shape": "sphere": analytic spheres (their tessellation kept).
  bool analytic_spheres = false;
};

/// N unit spheres of about T triangles (or objects of another mesh, of bounding radius 1) at seeded random positions
/// and orientations in a cube sized for the density, under Brownian motion reflected by the cube's walls. Slow steps
/// are 0.02 of the radius a frame, fast ones 0.5: fast motion breaks the frame-to-frame coherence that incremental
/// sorts rely on.
SceneDescription make_brownian(const BrownianOptions& options);

}  // namespace collide
