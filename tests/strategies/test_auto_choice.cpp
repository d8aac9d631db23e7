// --broad auto and --narrow auto: the rule's picks on each kind of machine and mesh, a name given
// kept as given, and a reason a user can read.
#include <gtest/gtest.h>

#include "generators/meshes.hpp"
#include "strategies/auto_choice.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::gpu_strategies_built;

TEST(AutoChoice, WithoutAGpuTheCellSweepAndTheTreeWalk) {
  const StrategyChoice c = choose_strategies("auto", "auto", {100000, 24}, /*gpu=*/false);
  EXPECT_EQ(c.broad, "cell-sweep");
  EXPECT_EQ(c.narrow, "obb-tree");
  EXPECT_NE(c.why.find("no GPU here"), std::string::npos) << c.why;
  EXPECT_NE(c.why.find("docs/decisions/auto-strategies.md"), std::string::npos) << c.why;
}

TEST(AutoChoice, OnAGpuEveryTrianglePairForSmallMeshesAndTheWarpsWalkForLargeOnes) {
  if (!gpu_strategies_built()) GTEST_SKIP() << "this build has no GPU strategies (built without CUDA)";
  const AutoPolicy policy;
  const StrategyChoice small = choose_strategies("auto", "auto", {4096, policy.all_triangles_up_to}, true);
  EXPECT_EQ(small.broad, "gpu-cell-sweep");
  EXPECT_EQ(small.narrow, "gpu-all-triangles");
  const StrategyChoice large = choose_strategies("auto", "auto", {16, policy.all_triangles_up_to + 1}, true);
  EXPECT_EQ(large.narrow, "gpu-warp");
  EXPECT_NE(large.why.find("largest mesh " + std::to_string(policy.all_triangles_up_to + 1)), std::string::npos)
      << large.why;
  // Every pick is a registered strategy.
  for (const StrategyChoice& c : {small, large}) {
    EXPECT_NO_THROW(find_broad(c.broad));
    EXPECT_NO_THROW(find_narrow(c.narrow));
  }
}

TEST(AutoChoice, ANameGivenStaysAndOnlyAutoIsExplained) {
  const StrategyChoice both = choose_strategies("linked-list", "all-triangles", {10, 8}, false);
  EXPECT_EQ(both.broad, "linked-list");
  EXPECT_EQ(both.narrow, "all-triangles");
  EXPECT_TRUE(both.why.empty());
  const StrategyChoice narrow_only = choose_strategies("sort-sweep", "auto", {10, 8}, false);
  EXPECT_EQ(narrow_only.broad, "sort-sweep");
  EXPECT_EQ(narrow_only.narrow, "obb-tree");
  EXPECT_EQ(narrow_only.why.find("--broad"), std::string::npos) << narrow_only.why;
}

// Only every triangle pair takes sheared poses and the world frame: auto picks what runs.
TEST(AutoChoice, ShearedPosesAndTheWorldFrameTakeEveryTrianglePair) {
  SceneShape sheared{100, 5000};
  sheared.general_affine = true;
  EXPECT_EQ(choose_strategies("auto", "auto", sheared, false).narrow, "all-triangles");
  SceneShape world{100, 24};
  world.world_frame = true;
  const StrategyChoice c = choose_strategies("cell-sweep", "auto", world, false);
  EXPECT_EQ(c.narrow, "all-triangles");
  EXPECT_NE(c.why.find("--frame world"), std::string::npos) << c.why;
  if (gpu_strategies_built()) {
    EXPECT_EQ(choose_strategies("auto", "auto", sheared, true).narrow, "gpu-all-triangles");
  }
  for (const char* name : {"all-triangles", "gpu-all-triangles"}) {
    bool registered = false;
    for (const auto& s : narrow_strategies())
      if (s.name == name) {
        registered = true;
        EXPECT_TRUE(s.handles_general_affine) << name;
        EXPECT_TRUE(s.world_frame) << name;
      }
    if (std::string(name) == "all-triangles") {
      EXPECT_TRUE(registered);
    }
  }
}

// A scene that declares analytic shapes gets the strategy that decides them as declared, in every
// precision (the shape strategies take them all).
TEST(AutoChoice, DeclaredShapesTakeTheShapeStrategies) {
  SceneShape declared{4096, 24};
  declared.analytic_shapes = true;
  const StrategyChoice cpu = choose_strategies("auto", "auto", declared, false);
  EXPECT_EQ(cpu.narrow, "shapes");
  EXPECT_NE(cpu.why.find("analytic shapes"), std::string::npos) << cpu.why;
  if (gpu_strategies_built()) {
    EXPECT_EQ(choose_strategies("auto", "auto", declared, true).narrow, "gpu-spheres");
  }
  SceneGeometry geometry;
  geometry.meshes = {Mesh(12), Mesh(24)};
  geometry.object_mesh = {0, 1};
  EXPECT_FALSE(shape_of(geometry).analytic_shapes);
  geometry.shapes = {AnalyticShape{}, AnalyticShape{AnalyticShape::Kind::Sphere, {0, 0, 0}, 1.0}};
  EXPECT_TRUE(shape_of(geometry).analytic_shapes);
  AnalyticShape capsule;
  capsule.kind = AnalyticShape::Kind::Capsule;
  capsule.radius = 0.5;
  geometry.shapes = {AnalyticShape{}, capsule};
  EXPECT_TRUE(shape_of(geometry).analytic_shapes) << "a capsule";
  EXPECT_FALSE(shape_of(geometry).only_tiled_shapes);
}

// Convex polytopes (with boxes) and no round shape: on the CPU `shapes`; on a GPU the meshes' rule,
// their triangles being the shapes exactly (gpu-spheres' polytope test is the slower there). A
// sphere or a capsule among them keeps gpu-spheres, which decides it as declared.
TEST(AutoChoice, ConvexPolytopesOnAGpuTakeTheMeshesRule) {
  SceneGeometry geometry;
  geometry.meshes = {Mesh(12), Mesh(60)};
  geometry.object_mesh = {0, 1};
  AnalyticShape box, convex, sphere;
  box.kind = AnalyticShape::Kind::Box;
  convex.kind = AnalyticShape::Kind::Convex;
  sphere.kind = AnalyticShape::Kind::Sphere;
  sphere.radius = 1;
  geometry.shapes = {box, convex};
  const SceneShape polytopes = shape_of(geometry);
  EXPECT_TRUE(polytopes.analytic_shapes);
  EXPECT_TRUE(polytopes.only_tiled_shapes);
  EXPECT_EQ(choose_strategies("auto", "auto", polytopes, false).narrow, "shapes");
  geometry.shapes = {box, AnalyticShape{}};
  SceneShape boxes = shape_of(geometry);
  EXPECT_FALSE(boxes.only_tiled_shapes) << "boxes alone: gpu-spheres decides them";
  EXPECT_TRUE(boxes.only_boxes);
  geometry.shapes = {sphere, convex};
  const SceneShape with_a_sphere = shape_of(geometry);
  EXPECT_FALSE(with_a_sphere.only_tiled_shapes);
  if (gpu_strategies_built()) {
    const StrategyChoice gpu = choose_strategies("auto", "auto", polytopes, true);
    EXPECT_EQ(gpu.narrow, "gpu-all-triangles");
    EXPECT_NE(gpu.why.find("convex polytopes"), std::string::npos) << gpu.why;
    SceneShape large = polytopes;
    large.largest_mesh = AutoPolicy{}.all_triangles_up_to + 1;
    EXPECT_EQ(choose_strategies("auto", "auto", large, true).narrow, "gpu-warp");
    EXPECT_EQ(choose_strategies("auto", "auto", with_a_sphere, true).narrow, "gpu-spheres");
    // Boxes: gpu-spheres' box test up to the policy's object count, the meshes' rule beyond it.
    boxes.objects = AutoPolicy{}.boxes_as_shapes_up_to;
    EXPECT_EQ(choose_strategies("auto", "auto", boxes, true).narrow, "gpu-spheres");
    boxes.objects += 1;
    const StrategyChoice many = choose_strategies("auto", "auto", boxes, true);
    EXPECT_EQ(many.narrow, "gpu-all-triangles");
    EXPECT_NE(many.why.find("boxes, over"), std::string::npos) << many.why;
  }
  boxes.objects = 10 * AutoPolicy{}.boxes_as_shapes_up_to;
  EXPECT_EQ(choose_strategies("auto", "auto", boxes, false).narrow, "shapes") << "the CPU's shapes at any count";
}

TEST(AutoChoice, TheShapeIsTheLargestMeshAnObjectInstances) {
  SceneGeometry geometry;
  geometry.meshes = {make_cube(1.0), make_uv_sphere(400, 1.0), make_uv_sphere(5000, 1.0)};
  geometry.object_mesh = {0, 1, 1, 0};  // the third mesh is instanced by none
  const SceneShape shape = shape_of(geometry);
  EXPECT_EQ(shape.objects, 4u);
  EXPECT_EQ(shape.largest_mesh, geometry.meshes[1].size());
}

}  // namespace
}  // namespace collide
