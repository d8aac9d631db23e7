// narrow `shapes`: an analytic capsule against a triangle mesh down the mesh's OBB tree
// (capsule_tree.hpp). The walk prunes and the leaves decide as the loop over every triangle does,
// so the two must agree on every capsule: seeded capsules touching, within 1e-9 and 1e-12 of
// touching, into and clear of a sphere, a torus, a terrain and a mesh of slivers and degenerate
// triangles, under plain, turned and scaled, far and barely-similar poses, in double and in exact
// rationals. On a large terrain the walk looks at a small share of the triangles, and the strategy
// gives the loop's answers with its counters saying so.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "collide/bounds.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/segment_distance.hpp"
#include "generators/families.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"
#include "strategies/narrow/spheres/capsule_tree.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;

Vec3<double> unit_vector(uint64_t seed, uint64_t stream, uint64_t counter) {
  const Vec3<double> v{normal(seed, stream, counter), normal(seed, stream, counter + 2),
                       normal(seed, stream, counter + 4)};
  return (1.0 / std::sqrt(dot(v, v))) * v;
}

// Slivers (heights down to 1e-12 of their length), needles, triangles of zero area (collinear,
// a repeated vertex, a single point) and a few plain ones, scattered in [-1, 1]^3.
Mesh degenerate_mesh(uint64_t seed) {
  Mesh mesh;
  for (uint64_t k = 0; k < 420; ++k) {
    const Vec3<double> p{2 * uniform(seed, k, 0) - 1, 2 * uniform(seed, k, 1) - 1, 2 * uniform(seed, k, 2) - 1};
    const Vec3<double> d = unit_vector(seed, k, 10), e = unit_vector(seed, k, 20);
    const double length = 0.05 + 0.4 * uniform(seed, k, 3);
    const Vec3<double> q = p + length * d;
    Vec3<double> r;
    switch (k % 7) {
      case 0: r = p + 0.4 * length * d + 1e-12 * length * e; break;  // a sliver
      case 1: r = p + 0.7 * length * d + 1e-7 * length * e; break;
      case 2: r = p + 0.37 * length * d; break;                     // collinear, between
      case 3: r = p + 2.0 * length * d; break;                      // collinear, beyond
      case 4: r = q; break;                                         // a repeated vertex
      case 5: r = q + 1e-9 * e; break;                              // a needle
      default: r = p + 0.5 * length * d + 0.6 * length * e; break;  // plain
    }
    if (k % 29 == 0) mesh.push_back({{p, p, p}});  // a point
    else mesh.push_back({{p, q, r}});
  }
  return mesh;
}

struct Placed {
  std::string name;
  Pose pose;
};

// The poses a mesh is tried under: none, turned and scaled, far from the origin (where a double's
// step is large against small capsules), and one read from a matrix of 7 digits (a similarity
// only within make_pose's tolerance).
std::vector<Placed> poses(uint64_t seed) {
  std::vector<Placed> out;
  out.push_back({"identity", make_similarity_pose(Mat3<double>::identity(), 1.0, {0, 0, 0})});
  out.push_back({"turned", make_similarity_pose(random_rotation(seed, 1), 0.37, {10, -3, 7})});
  out.push_back({"far", make_similarity_pose(random_rotation(seed, 2), 2.5, {4e4, -1e4, 2e4})});
  const Mat3<double> rot = random_rotation(seed, 3);
  double m[16] = {0, 0, 0, 1.5, 0, 0, 0, -2, 0, 0, 0, 0.25, 0, 0, 0, 1};
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m[4 * r + c] = std::round(1.7 * rot(r, c) * 1e6) / 1e6;
  std::string why;
  const std::optional<Pose> rounded = make_pose(m, why);
  EXPECT_TRUE(rounded && rounded->similarity) << why;
  if (rounded) out.push_back({"7 digits", *rounded});
  return out;
}

// From segment [a, b] to the nearest triangle moved by `move`, `near` one of them: the triangles
// whose box is farther than that one from the segment's box cannot be nearer.
template <class Move>
double least_distance(Vec3<double> a, Vec3<double> b, const Mesh& mesh, const Triangle<double>& near,
                      const Move& move) {
  double best = segment_triangle_distance2(a, b, move(near));
  const SegmentBox within(a, b, std::sqrt(best));
  for (const Triangle<double>& model : mesh) {
    const Triangle<double> t = move(model);
    if (!within.apart(t)) best = std::min(best, segment_triangle_distance2(a, b, t));
  }
  return std::sqrt(best);
}

template <class Move>
double farthest_distance(Vec3<double> a, Vec3<double> b, const Mesh& mesh, const Move& move) {
  double best = 0;
  for (const Triangle<double>& t : mesh)
    for (const auto& v : move(t).v) best = std::max(best, point_segment_distance2(v, a, b));
  return std::sqrt(best);
}

struct Agreement {
  std::size_t capsules = 0, double_hits = 0, exact_hits = 0;
  uint64_t loop_tests = 0, walk_tests = 0;
};

// Capsules near a seeded point of a seeded triangle, on either side, at heights and lengths over
// decades, their radius set from their distance d to the mesh as each mode sees it (double: the
// capsule moved into the model frame; exact: the triangles moved into the world): d itself,
// d (1 +- 1e-9), d (1 +- 1e-12), into it, clear of it, and, where `containment`, at the farthest
// vertex's distance (the mesh just inside the capsule). Each is tested by the loop and by the walk,
// in double and exactly, and must get the same answers.
void compare_on(const Mesh& mesh, const Placed& placed, uint64_t seed, std::size_t capsules, bool containment,
                Agreement& out) {
  SCOPED_TRACE(placed.name);
  const ObbForest<double> forest = build_forest<double>({mesh});
  const ObbForestView<double> view = view_of(forest);
  const double radius = mesh_radii({mesh})[0];
  const double size = bounding_sphere(mesh).radius;
  const Pose& pose = placed.pose;
  CapsuleWalk walk;
  for (uint64_t k = 0; k < capsules; ++k) {
    const Triangle<double>& t = mesh[random_bits(seed, 1000 + k, 0) % mesh.size()];
    double u = uniform(seed, 1000 + k, 1), v = uniform(seed, 1000 + k, 2);
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const Vec3<double> on = t.v[0] + u * (t.v[1] - t.v[0]) + v * (t.v[2] - t.v[0]);
    Vec3<double> n = cross(t.v[1] - t.v[0], t.v[2] - t.v[0]);
    n = dot(n, n) > 1e-30 ? (1.0 / std::sqrt(dot(n, n))) * n : unit_vector(seed, 1000 + k, 3);
    const double side = k % 2 ? 1.0 : -1.0;
    const double height = size * std::pow(10.0, -4 + 2.5 * uniform(seed, 1000 + k, 10));
    const double length = k % 5 == 0 ? 0.0 : size * std::pow(10.0, -3 + 2 * uniform(seed, 1000 + k, 11));
    // From `height` off the triangle's plane, away from it (most do not cross the mesh).
    Vec3<double> dir = unit_vector(seed, 1000 + k, 12);
    if (dot(dir, side * n) < 0) dir = -dir;
    const Vec3<double> end = on + side * height * n;
    // The world capsule's ends, and the model capsule double tests (moved back, as the strategy does).
    const Vec3<double> wa = pose.affine.apply(end), wb = pose.affine.apply(end + length * dir);
    const WorldCapsule probe = capsule_in_model_frame({wa, wb, pose.scale}, pose);
    const auto in_model = [](const Triangle<double>& x) { return x; };
    const auto in_world = [&](const Triangle<double>& x) { return pose.affine.apply(x); };
    // Containment takes every triangle to the exact test: a few of them.
    const bool contain = containment && k % 40 == 9;
    const auto radius_for = [&](double d, double farthest, double unit) {
      double r;
      switch (k % 10) {
        case 0: r = d; break;
        case 1: r = d * (1 + 1e-9); break;
        case 2: r = d * (1 - 1e-9); break;
        case 3: r = d * (1 + 1e-12); break;
        case 4: r = d * (1 - 1e-12); break;
        case 5: r = d * 1.5 + 0.01 * height * unit; break;  // into the mesh
        case 6: r = d * 0.5; break;                         // clear of it
        case 7: r = d * (1 - 1e-6); break;
        case 8: r = d * 0.9; break;
        default: r = contain ? farthest * (k % 80 == 9 ? 1 + 1e-9 : 1 - 1e-9) : d * (1 + 1e-6);
      }
      return r > 0 ? r : 0.5 * height * unit;  // 0: the segment crosses the mesh
    };
    const double d = least_distance(probe.a, probe.b, mesh, t, in_model);
    const double r = radius_for(d, contain ? farthest_distance(probe.a, probe.b, mesh, in_model) : 0, 1.0);
    const double dw = least_distance(wa, wb, mesh, t, in_world);
    const double rw = radius_for(dw, contain ? farthest_distance(wa, wb, mesh, in_world) : 0, pose.scale);
    const WorldCapsule model = capsule_in_model_frame({wa, wb, r * pose.scale}, pose);
    const WorldCapsule world{wa, wb, rw};
    uint64_t loop_tests = 0;
    const bool loop_double = capsule_meets_mesh_double(model, mesh, loop_tests);
    const uint64_t before = walk.triangle_tests;
    const bool walk_double = capsule_meets_tree_double(model, view, forest.mesh_root[0], radius, walk);
    ASSERT_EQ(walk_double, loop_double) << "double, capsule " << k << " radius " << r << " d " << d;
    out.walk_tests += walk.triangle_tests - before;
    out.loop_tests += loop_tests;
    const bool loop_exact = capsule_meets_mesh_exactly(world, mesh, pose.affine, loop_tests);
    const bool walk_exact = capsule_meets_tree_exactly(world, view, forest.mesh_root[0], pose.affine, radius, walk);
    ASSERT_EQ(walk_exact, loop_exact) << "exact, capsule " << k << " radius " << rw << " d " << dw;
    ++out.capsules;
    out.double_hits += loop_double;
    out.exact_hits += loop_exact;
  }
}

void expect_agreement(const std::string& what, const Mesh& mesh, uint64_t seed, std::size_t capsules,
                      bool containment) {
  SCOPED_TRACE(what);
  Agreement all;
  for (const Placed& p : poses(seed)) {
    compare_on(mesh, p, seed, capsules, containment, all);
    if (::testing::Test::HasFatalFailure()) return;
  }
  // Neither always nor never met: the sample straddles the boundary.
  EXPECT_GT(all.double_hits, all.capsules / 5);
  EXPECT_LT(all.double_hits, all.capsules * 4 / 5);
  EXPECT_GT(all.exact_hits, all.capsules / 5);
  EXPECT_LT(all.exact_hits, all.capsules * 4 / 5);
  ::testing::Test::RecordProperty(
      what, "capsules " + std::to_string(all.capsules) + ", met " + std::to_string(all.double_hits) + " (double) " +
                std::to_string(all.exact_hits) + " (exact), triangle tests " + std::to_string(all.loop_tests) +
                " (loop, double) " + std::to_string(all.walk_tests) + " (walk, double)");
}

TEST(CapsuleTree, TheWalkGivesTheLoopsAnswerOnASphere) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  expect_agreement("sphere", make_uv_sphere(800, 1.0), seed, 256, true);
}

TEST(CapsuleTree, TheWalkGivesTheLoopsAnswerOnATorus) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  expect_agreement("torus", make_torus(900, 1.0, 0.35), seed, 256, true);
}

TEST(CapsuleTree, TheWalkGivesTheLoopsAnswerOnATerrain) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  // As the ground family makes its terrain: a height field of bumps, 20,000 triangles.
  const HeightField field = make_height_field(20000, 40, 40, 4, 12, seed % 1000);
  expect_agreement("terrain", make_terrain(field), seed, 160, false);
}

TEST(CapsuleTree, TheWalkGivesTheLoopsAnswerOnSliversAndDegenerateTriangles) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  expect_agreement("degenerate", degenerate_mesh(seed), seed, 320, true);
}

// The box test: a segment is clear of a box exactly when it is farther than the reach from it
// (the grown box's corners aside, where the test is conservative); it is never clear of a box it
// comes within reach of.
TEST(CapsuleTree, TheBoxTestNeverPrunesABoxWithinReach) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::size_t clear = 0, near = 0;
  for (uint64_t k = 0; k < 20000; ++k) {
    Obb<double> box;
    box.axes = random_rotation(seed, 5000 + k);
    box.center = {normal(seed, k, 0), normal(seed, k, 2), normal(seed, k, 4)};
    box.half = {0.1 + uniform(seed, k, 6), 0.01 * uniform(seed, k, 7), 0.1 + uniform(seed, k, 8)};
    const Vec3<double> a = box.center + Vec3<double>{normal(seed, k, 10), normal(seed, k, 12), normal(seed, k, 14)};
    const Vec3<double> b = k % 4 == 0 ? a
                                      : a + Vec3<double>{normal(seed, k, 16), normal(seed, k, 18), normal(seed, k, 20)};
    const double reach = 0.6 * uniform(seed, k, 22);
    // In the box's frame: the distance to the solid box, independently.
    const Vec3<double> p0 = transpose_mul(box.axes, a - box.center), p1 = transpose_mul(box.axes, b - box.center);
    const double distance = std::sqrt(segment_box_distance2(p0, p1, box.half));
    const bool is_clear = segment_clear_of_box(a, b, box, reach);
    if (distance <= reach * (1 + 1e-9)) {
      ASSERT_FALSE(is_clear) << k << " distance " << distance << " reach " << reach;
      ++near;
    }
    // Farther than the grown box's diagonal reach: nothing but the corners' slack between them.
    if (distance > reach * std::sqrt(3.0) * (1 + 1e-9)) {
      EXPECT_TRUE(is_clear) << k;
    }
    clear += is_clear;
  }
  EXPECT_GT(near, 2000u);
  EXPECT_GT(clear, 2000u);
}

// On a terrain of 200,000 triangles a capsule resting on it, or a little above, looks at a few
// leaves: every triangle the walk hands to its leaf test, box test or not, counted.
TEST(CapsuleTree, OnALargeTerrainTheWalkLooksAtFewTriangles) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const HeightField field = make_height_field(200000, 100, 100, 10, 12, seed % 1000);
  const Mesh terrain = make_terrain(field);
  const ObbForest<double> forest = build_forest<double>({terrain});
  const ObbForestView<double> view = view_of(forest);
  const double radius = mesh_radii({terrain})[0];
  CapsuleWalk walk;
  uint64_t looked_at = 0, met = 0;
  constexpr int kCapsules = 200;
  for (int k = 0; k < kCapsules; ++k) {
    // Over a vertex of the grid: half of them 0.2 into the surface there, half 0.3 above every
    // point of it within their reach.
    const auto i = std::size_t(double(field.nx) * (0.05 + 0.9 * uniform(seed, 7000 + k, 0)));
    const auto j = std::size_t(double(field.nz) * (0.05 + 0.9 * uniform(seed, 7000 + k, 1)));
    const double x = field.size_x * double(i) / double(field.nx), z = field.size_z * double(j) / double(field.nz);
    const double bottom = k % 2 ? field.at(i, j) - 0.2 : field.highest_near(x, z, 1.5) + 0.3;
    const Vec3<double> dir = unit_vector(seed, 7000 + k, 2);
    const double r = 0.5;
    const Vec3<double> middle{x, bottom + r + 0.5 * std::fabs(dir.y), z};
    const WorldCapsule c{middle - 0.5 * dir, middle + 0.5 * dir, r};
    met += walk_capsule_tree(view, forest.mesh_root[0], model_segment_double(c, radius), walk,
                             [&](const Triangle<double>& t, uint64_t& tested) {
                               ++looked_at;
                               return capsule_meets_mesh_triangle_double(c, SegmentBox(c.a, c.b, c.radius), t, tested);
                             });
  }
  const double per_capsule = double(looked_at) / kCapsules, boxes = double(walk.box_tests) / kCapsules;
  EXPECT_LT(per_capsule, 0.05 * double(terrain.size())) << "triangles looked at, per capsule";
  EXPECT_LT(boxes, 0.05 * double(terrain.size())) << "nodes tested, per capsule";
  EXPECT_EQ(met, uint64_t(kCapsules / 2)) << "the ones into the surface";
  RecordProperty("per_capsule", "triangles looked at " + std::to_string(per_capsule) + ", tested " +
                                    std::to_string(double(walk.triangle_tests) / kCapsules) + ", nodes " +
                                    std::to_string(boxes) + " of " + std::to_string(terrain.size()) + " triangles");
}

// The strategy end to end: the ground family's scene of analytic capsules resting on (or above) a
// terrain of 100,000 triangles. In every mode `shapes` runs, each capsule-terrain candidate gets
// the loop's answer, and the counters show the walk: node tests reported, and node plus triangle
// tests per pair a small share of the terrain's triangles.
TEST(CapsuleTree, ShapesWalksTheTerrainsTreeInEveryMode) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  GroundOptions o;
  o.objects = 60;
  o.mesh_spec = nlohmann::json{
      {"generator", "capsule"}, {"triangles", 80}, {"radius", 0.4}, {"half_length", 0.6}, {"shape", "capsule"}};
  o.terrain_triangles = 100000;
  o.resting = 0.7;
  o.gap = 0;
  o.frames = 2;
  o.seed = seed % 1000;
  const Replay replay = test::record(make_ground(o));
  const SceneGeometry& g = replay.geometry;
  const uint32_t terrain_object = uint32_t(g.object_count() - 1), terrain_mesh = g.object_mesh[terrain_object];
  const Mesh& terrain = g.meshes[terrain_mesh];
  ASSERT_GT(terrain.size(), 95000u);
  const AnalyticShape capsule = g.shape_of_mesh(g.object_mesh[0]);
  ASSERT_EQ(capsule.kind, AnalyticShape::Kind::Capsule);
  for (Precision p : {Precision::Double, Precision::Filtered, Precision::Exact}) {
    SCOPED_TRACE(to_string(p));
    const RunResult run = run_replay(replay, config(kReferenceBroad, "shapes", p));
    std::size_t pairs = 0, hits = 0;
    auto broad = find_broad(kReferenceBroad).make({});
    broad->prepare(g);
    std::vector<Pair> candidates;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      const std::span<const Pose> poses = replay.frame(f);
      const Pose& ground = poses[terrain_object];
      broad->find_pairs(poses, candidates);
      for (const Pair& pair : candidates) {
        if (pair.j != terrain_object) continue;
        const uint32_t i = pair.i;
        const WorldCapsule c = world_capsule(capsule, poses[i]);
        uint64_t tested = 0;
        const bool loop = p == Precision::Double
                              ? capsule_meets_mesh_double(capsule_in_model_frame(c, ground), terrain, tested)
                              : capsule_meets_mesh_exactly(c, terrain, ground.affine, tested);
        const bool hit = std::binary_search(run.frames[f].begin(), run.frames[f].end(), pair);
        EXPECT_EQ(hit, loop) << "frame " << f << " capsule " << i;
        ++pairs;
        hits += loop;
      }
    }
    EXPECT_GT(hits, pairs / 5);
    EXPECT_LT(hits, pairs * 4 / 5);
    EXPECT_GT(run.counters.box_tests, 0u) << "node tests: the walk's";
    EXPECT_GT(run.counters.triangle_tests, 0u);
    const double per_pair = double(run.counters.box_tests + run.counters.triangle_tests) / double(pairs);
    EXPECT_LT(per_pair, 0.05 * double(terrain.size())) << "node and triangle tests, per capsule-terrain pair";
    RecordProperty("tests_per_pair_" + std::string(to_string(p)), std::to_string(per_pair));
  }
}

}  // namespace
}  // namespace collide
