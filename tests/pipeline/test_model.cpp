// --model: a mesh within the tolerance of its bounding sphere is taken as that sphere, and said;
// auto replaces no tessellation; what a tolerance costs shows against the mesh's own answer.
#include <gtest/gtest.h>

#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "generators/meshes.hpp"
#include "pipeline/model.hpp"
#include "pipeline/pipeline.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

TEST(Model, ParsesItsThreeForms) {
  EXPECT_FALSE(parse_model("off").enabled);
  EXPECT_TRUE(parse_model("auto").enabled);
  EXPECT_EQ(parse_model("auto").tolerance, 0);
  EXPECT_EQ(parse_model("tolerance=0.05").tolerance, 0.05);
  for (const char* bad : {"on", "tolerance=", "tolerance=1", "tolerance=-0.1", "tolerance=0.1x"})
    EXPECT_THROW(parse_model(bad), InputError) << bad;
}

TEST(Model, TheDeviationOfSpheresCubesAndTori) {
  double radius = 0;
  const double fine = sphere_deviation(make_uv_sphere(1000, 2.0), {0, 0, 0}, radius);
  EXPECT_NEAR(radius, 2.0, 1e-12);
  EXPECT_GT(fine, 0);
  EXPECT_LT(fine, 0.02);
  EXPECT_GT(sphere_deviation(make_uv_sphere(24, 1.0), {0, 0, 0}, radius), fine);
  // A cube's faces come within 1 / sqrt(3) of its corners' radius.
  EXPECT_NEAR(sphere_deviation(make_cube(1.0), {0, 0, 0}, radius), 1 - 1 / std::sqrt(3.0), 1e-12);
  EXPECT_GT(sphere_deviation(make_torus(400, 1.0, 0.3), {0, 0, 0}, radius), 0.5);
}

TEST(Model, ATolerancePicksTheMeshesWithinItAndSaysSo) {
  SceneGeometry geometry;
  geometry.meshes = {make_uv_sphere(1000, 1.0), make_uv_sphere(24, 1.0), make_torus(400, 1.0, 0.3)};
  geometry.object_mesh = {0, 1, 2};
  SceneGeometry untouched = geometry;
  EXPECT_TRUE(model_shapes(untouched, parse_model("auto")).empty());
  EXPECT_TRUE(model_shapes(untouched, parse_model("off")).empty());
  const std::vector<std::string> said = model_shapes(geometry, parse_model("tolerance=0.02"));
  ASSERT_EQ(said.size(), 1u);
  EXPECT_NE(said[0].find("model: mesh 0 (1000 triangles)"), std::string::npos) << said[0];
  EXPECT_EQ(geometry.shape_of_mesh(0).kind, AnalyticShape::Kind::Sphere);
  EXPECT_NEAR(geometry.shape_of_mesh(0).radius, 1.0, 1e-12);
  EXPECT_EQ(geometry.shape_of_mesh(1).kind, AnalyticShape::Kind::Mesh);
  EXPECT_EQ(geometry.shape_of_mesh(2).kind, AnalyticShape::Kind::Mesh);
}

// Two 24-triangle spheres a little closer than their radii: the true spheres meet, their
// tessellations (inside the spheres) do not. The model's answer is the sphere's; the cost of the
// tolerance is that pair, counted against the mesh's answer.
TEST(Model, WhatATolerancePaysShowsAgainstTheMesh) {
  Replay replay;
  replay.geometry.meshes = {make_uv_sphere(24, 1.0)};
  replay.geometry.object_mesh = {0, 0};
  replay.poses = {make_similarity_pose(Mat3<double>::identity(), 1.0, {0, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {1.95, 0, 0})};
  PipelineConfig spheres = test::config(kReferenceBroad, "spheres", Precision::Exact);
  const RunResult as_mesh = run_replay(replay, spheres);
  EXPECT_TRUE(as_mesh.frames[0].empty()) << "the tessellations should not touch";
  model_shapes(replay.geometry, parse_model("tolerance=0.3"));
  const RunResult as_sphere = run_replay(replay, spheres);
  ASSERT_EQ(as_sphere.frames[0].size(), 1u);
  EXPECT_EQ(disagreement(as_mesh.frames, as_sphere.frames).extra, 1u);
}

}  // namespace
}  // namespace collide
