#include "strategies/auto_choice.hpp"

#include <algorithm>

#include "strategies/registry.hpp"

namespace collide {

SceneShape shape_of(const SceneGeometry& geometry) {
  SceneShape shape;
  shape.objects = geometry.object_count();
  for (uint32_t m : geometry.object_mesh) shape.largest_mesh = std::max(shape.largest_mesh, geometry.meshes[m].size());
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
    why = "--broad " + c.broad + (use_gpu ? " (a GPU here" : " (no GPU here") +
          "; the cell sweep was the fastest broad phase at every size measured, 1K to 4M objects)";
  }
  if (narrow == kAutoStrategy) {
    // On a GPU machine a GPU narrow phase, after a GPU broad phase or a CPU one (its candidates
    // uploaded).
    if (!use_gpu) {
      c.narrow = "obb-tree";
      why += std::string(why.empty() ? "" : ", ") +
             "--narrow obb-tree (on the CPU the tree walk beat every triangle pair from 8 triangles up)";
    } else {
      const bool small = shape.largest_mesh <= policy.all_triangles_up_to;
      c.narrow = small ? "gpu-all-triangles" : "gpu-warp";
      why += std::string(why.empty() ? "" : ", ") + "--narrow " + c.narrow + " (largest mesh " +
             std::to_string(shape.largest_mesh) + " triangles, " + (small ? "at most " : "over ") +
             std::to_string(policy.all_triangles_up_to) +
             (small ? ": every triangle pair beats the tree walk there)" : ": the warp's tree walk is the fastest)");
    }
  }
  if (!why.empty()) c.why = "auto: " + why + " (docs/decisions/auto-strategies.md)";
  return c;
}

}  // namespace collide
