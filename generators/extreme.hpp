#pragma once
// Scenes at the extremes of floating point, for the accuracy study: far from the origin, tiny and
// huge scales, gaps down to 1e-15 relative, exact touching (face, edge, vertex), coplanar faces,
// degenerate triangles, slivers, nested objects, and rotated copies of them. Each is two objects
// in one frame. Coordinates are chosen exactly representable in double where that is possible,
// so the answer is known by construction; a rotated copy rounds, and the exact oracle decides.
#include <optional>
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

struct ExtremeScene {
  std::string family;  ///< far, scale, gap, touching, coplanar, degenerate, sliver, nested, rotated
  std::string name;    ///< unique, e.g. "far-1e9-gap-2^-20"
  Replay replay;
  std::optional<bool> collide;  ///< whether objects 0 and 1 touch, where known by construction
};

/// Every extreme scene, the same list on every call.
const std::vector<ExtremeScene>& extreme_scenes();

/// Throws UnsupportedError naming the known scenes when `name` is none of them.
const ExtremeScene& find_extreme_scene(const std::string& name);

}  // namespace collide
