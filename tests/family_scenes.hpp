#pragma once
// One small scene of every generated family, for the tests that hold every strategy to the
// reference on each: few objects and triangles, crowded enough that pairs touch and miss.
#include <string>
#include <utility>
#include <vector>

#include "generators/families.hpp"
#include "test_support.hpp"

namespace collide::test {

inline std::vector<std::pair<std::string, SceneDescription>> family_scenes(uint64_t seed, std::size_t frames) {
  frames = test_frames(frames);
  std::vector<std::pair<std::string, SceneDescription>> out;
  BrownianOptions brownian;
  brownian.objects = 150;
  brownian.density = 0.15;
  brownian.seed = seed;
  brownian.frames = frames;
  out.emplace_back("brownian", make_brownian(brownian));
  brownian.speed = Speed::Fast;
  out.emplace_back("brownian fast", make_brownian(brownian));
  MixedSizesOptions mixed;
  mixed.objects = 150;
  mixed.density = 0.2;
  mixed.seed = seed;
  mixed.frames = frames;
  out.emplace_back("mixed-sizes", make_mixed_sizes(mixed));
  GroundOptions ground;
  ground.objects = 60;
  ground.terrain_triangles = 2000;
  ground.resting = 0.5;
  ground.density = 0.1;
  ground.seed = seed;
  ground.frames = frames;
  out.emplace_back("ground", make_ground(ground));
  PileOptions pile;
  pile.objects = 64;
  pile.seed = seed;
  pile.frames = frames;
  out.emplace_back("pile", make_pile(pile));
  pile.speed = Speed::Fast;
  out.emplace_back("pile fast", make_pile(pile));
  ClustersOptions clusters;
  clusters.objects = 150;
  clusters.clusters = 3;
  clusters.seed = seed;
  clusters.frames = frames;
  out.emplace_back("clusters", make_clusters(clusters));
  BigMeshesOptions big;
  big.triangles = 600;
  big.seed = seed;
  big.frames = frames;
  out.emplace_back("big-meshes tori", make_big_meshes(big));
  big.shape = BigShape::Blob;
  big.objects = 4;
  out.emplace_back("big-meshes blobs", make_big_meshes(big));
  return out;
}

}  // namespace collide::test
