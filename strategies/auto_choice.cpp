#include "strategies/auto_choice.hpp"

#include <algorithm>

#include "strategies/registry.hpp"

namespace collide {

SceneShape shape_of(const SceneGeometry& geometry) {
  SceneShape shape;
  shape.objects = geometry.object_count();
  bool round = false, convex = false, box = false;
  for (uint32_t m : geometry.object_mesh) {
    shape.largest_mesh = std::max(shape.largest_mesh, geometry.meshes[m].size());
    const AnalyticShape::Kind kind = geometry.shape_of_mesh(m).kind;
    shape.analytic_shapes = shape.analytic_shapes || kind != AnalyticShape::Kind::Mesh;
    round = round || kind == AnalyticShape::Kind::Sphere || kind == AnalyticShape::Kind::Capsule;
    convex = convex || kind == AnalyticShape::Kind::Convex;
    box = box || kind == AnalyticShape::Kind::Box;
  }
  shape.only_tiled_shapes = convex && !round;
  shape.only_boxes = box && !convex && !round;
  return shape;
}

SceneShape shape_of(const Replay& replay) {
  SceneShape shape = shape_of(replay.geometry);
  shape.general_affine = std::any_of(replay.poses.begin(), replay.poses.end(),
                                     [](const Pose& p) { return !p.similarity; });
  return shape;
}

namespace {

bool registered_broad(const std::string& name) {
  const auto& table = broad_strategies();
  return std::any_of(table.begin(), table.end(), [&](const BroadStrategy& s) { return s.name == name; });
}

}  // namespace

StrategyChoice choose_strategies(const std::string& broad, const std::string& narrow, const SceneShape& shape, bool gpu,
                                 const AutoPolicy& policy) {
  StrategyChoice c{broad, narrow, ""};
  // A GPU only where this build has the GPU strategies and the machine one that runs them.
  const bool use_gpu = gpu && registered_broad("gpu-cell-sweep");
  std::string why;
  if (broad == kAutoStrategy) {
    c.broad = use_gpu ? "gpu-cell-sweep" : "cell-sweep";
    why = "--broad " + c.broad + (use_gpu ? " (a GPU here)" : " (no GPU here)");
  }
  if (narrow == kAutoStrategy) {
    // On a GPU machine a GPU narrow phase, after a GPU broad phase or a CPU one (its candidates
    // uploaded). Only every triangle pair takes sheared poses and the world frame.
    const bool all_pairs = shape.general_affine || shape.world_frame;
    const bool small = shape.largest_mesh <= policy.all_triangles_up_to;
    // Polytopes, or many boxes, without a round shape: on a GPU the meshes' phases on their
    // triangles (which are the shapes exactly) are the faster.
    const bool many_boxes = shape.only_boxes && shape.objects > policy.boxes_as_shapes_up_to;
    const bool tiled_on_gpu = use_gpu && (shape.only_tiled_shapes || many_boxes);
    std::string reason;
    if (all_pairs) {
      c.narrow = use_gpu ? "gpu-all-triangles" : "all-triangles";
      reason = shape.world_frame ? "--frame world" : "a pose with shear or a non-uniform scale";
    } else if (shape.analytic_shapes && !tiled_on_gpu) {
      // The scene says what its shapes are: the strategy that decides them as such.
      c.narrow = use_gpu ? "gpu-spheres" : "shapes";
      reason = "the scene declares analytic shapes";
    } else if (shape.analytic_shapes) {
      c.narrow = small ? "gpu-all-triangles" : "gpu-warp";
      reason = (many_boxes ? "the scene's shapes are boxes, over " + std::to_string(policy.boxes_as_shapes_up_to) +
                                 " objects, whose triangles are the shapes"
                           : std::string("the scene's shapes are convex polytopes and boxes, whose triangles are the "
                                         "shapes")) +
               "; largest mesh " + std::to_string(shape.largest_mesh) + " triangles, " +
               (small ? "at most " : "over ") + std::to_string(policy.all_triangles_up_to);
    } else if (!use_gpu) {
      c.narrow = "obb-tree";
      reason = "no GPU here";
    } else {
      c.narrow = small ? "gpu-all-triangles" : "gpu-warp";
      reason = "largest mesh " + std::to_string(shape.largest_mesh) + " triangles, " + (small ? "at most " : "over ") +
               std::to_string(policy.all_triangles_up_to);
    }
    why += std::string(why.empty() ? "" : ", ") + "--narrow " + c.narrow + " (" + reason + ")";
  }
  if (!why.empty()) c.why = "auto: " + why + "; the rule and its runs: docs/decisions/auto-strategies.md";
  return c;
}

}  // namespace collide
