#pragma once
// `--broad auto` and `--narrow auto`: the strategies picked from what a scene shows and what this
// machine has, by a rule read off the benchmarks (docs/decisions/auto-strategies.md says which
// runs), with the reason given to the user.
#include <cstddef>
#include <string>

#include "collide/scene.hpp"

namespace collide {

inline constexpr const char* kAutoStrategy = "auto";

/// What the rule reads of a scene.
struct SceneShape {
  std::size_t objects = 0;
  std::size_t largest_mesh = 0;  ///< triangles of the largest mesh an object instances
  bool general_affine = false;   ///< some pose has shear or a non-uniform scale
  bool world_frame = false;      ///< --frame world asked for
  bool analytic_shapes = false;  ///< some object's mesh is declared (or modelled as) an analytic shape
  /// Every declared shape is one whose triangles are the shape exactly (a box or a convex polytope)
  /// and one is a convex polytope: the meshes' strategies give the shapes' answers.
  bool only_tiled_shapes = false;
  /// Every declared shape is a box (no sphere, capsule or convex polytope).
  bool only_boxes = false;
};
SceneShape shape_of(const SceneGeometry& geometry);
/// With the poses too: whether some pose is a general affine map.
SceneShape shape_of(const Replay& replay);

/// The rule's thresholds, as data.
struct AutoPolicy {
  /// GPU narrow phase: every triangle pair (gpu-all-triangles) while the largest mesh has at most
  /// this many triangles, else the warp's tree walk (gpu-warp).
  std::size_t all_triangles_up_to = 96;
  /// A GPU scene whose declared shapes are all boxes: gpu-spheres' box test up to this many objects,
  /// beyond it the meshes' rule on the boxes' 12 triangles (the two cross over between 64K and 1M).
  std::size_t boxes_as_shapes_up_to = 262144;
};

struct StrategyChoice {
  std::string broad, narrow;
  std::string why;  ///< one line: what was picked and why (empty where nothing was auto)
};

/// `broad` and `narrow` as given, each "auto" replaced by the rule's pick for `shape` on a machine
/// with (`gpu`) or without a usable GPU.
StrategyChoice choose_strategies(const std::string& broad, const std::string& narrow, const SceneShape& shape, bool gpu,
                                 const AutoPolicy& policy = {});

}  // namespace collide
