// narrow `shapes` on analytic capsules: the distances they are decided by against sampling, the
// surface rule at hand-made edges (touching, containment, a capsule of zero length being a sphere),
// the box rule against the box's own triangles, and Brownian capsules among spheres, boxes and
// meshes against the exact oracle on their tessellations, away from the tessellation's error.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "collide/error.hpp"
#include "collide/exact.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/scene_description.hpp"
#include "collide/segment_distance.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"
#include "strategies/narrow/spheres/sphere_contact.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;

Vec3<double> random_point(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  return {u(rng), u(rng), u(rng)};
}

double length(Vec3<double> v) { return std::sqrt(dot(v, v)); }

// Sampling finds an upper bound on the least distance; a grid of step 1/N over the parameters is
// within (the lengths' sum) / N of every point, so the true distance is at least the sampled one
// minus that reach.
TEST(Capsules, SegmentDistancesAgreeWithSampling) {
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 150; ++trial) {
    const Vec3<double> p0 = random_point(rng, 1), p1 = trial % 10 == 0 ? p0 : random_point(rng, 1);
    const Vec3<double> q0 = random_point(rng, 1), q1 = trial % 7 == 0 ? q0 + 0.5 * (p1 - p0) : random_point(rng, 1);
    const Triangle<double> tri{{q0, q1, random_point(rng, 1)}};
    constexpr int kSegment = 300, kTriangle = 50;
    double sampled_segments = 1e300, sampled_triangle = 1e300;
    for (int i = 0; i <= kSegment; ++i) {
      const Vec3<double> p = p0 + (double(i) / kSegment) * (p1 - p0);
      for (int j = 0; j <= kSegment; ++j)
        sampled_segments = std::min(sampled_segments, length(p - (q0 + (double(j) / kSegment) * (q1 - q0))));
    }
    for (int i = 0; i <= kTriangle; ++i) {
      const Vec3<double> p = p0 + (double(i) / kTriangle) * (p1 - p0);
      for (int j = 0; j <= kTriangle; ++j)
        for (int k = 0; j + k <= kTriangle; ++k)
          sampled_triangle = std::min(sampled_triangle,
                                      length(p - (tri.v[0] + (double(j) / kTriangle) * (tri.v[1] - tri.v[0]) +
                                                  (double(k) / kTriangle) * (tri.v[2] - tri.v[0]))));
    }
    const double d = std::sqrt(segment_segment_distance2(p0, p1, q0, q1));
    EXPECT_LE(d, sampled_segments + 1e-12) << trial;
    EXPECT_GE(d, sampled_segments - (length(p1 - p0) + length(q1 - q0)) / kSegment) << trial;
    const double dt = std::sqrt(segment_triangle_distance2(p0, p1, tri));
    EXPECT_LE(dt, sampled_triangle + 1e-12) << trial;
    EXPECT_GE(dt, sampled_triangle -
                      (length(p1 - p0) + length(tri.v[1] - tri.v[0]) + length(tri.v[2] - tri.v[0])) / kTriangle)
        << trial;
  }
}

TEST(Capsules, SegmentDistancesAtHandMadeEdges) {
  EXPECT_EQ(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}), 0.0) << "crossing";
  EXPECT_EQ(segment_segment_distance2({-1, 0, 0}, {1, 0, 0}, {0, -1, 2}, {0, 1, 2}), 4.0) << "skew, 2 apart";
  EXPECT_EQ(segment_segment_distance2({0, 0, 0}, {1, 0, 0}, {3, 1, 0}, {5, 1, 0}), 5.0) << "collinear-parallel, ends";
  EXPECT_EQ(segment_segment_distance2({0, 0, 0}, {4, 0, 0}, {1, 1, 0}, {3, 1, 0}), 1.0) << "parallel, overlapping";
  EXPECT_EQ(segment_segment_distance2({2, 3, 0}, {2, 3, 0}, {0, 0, 0}, {4, 0, 0}), 9.0) << "a point";
  const Triangle<double> tri{{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}};
  EXPECT_EQ(segment_triangle_distance2({1, 1, -1}, {1, 1, 1}, tri), 0.0) << "through the face";
  EXPECT_EQ(segment_triangle_distance2({1, 1, 2}, {1, 1, 5}, tri), 4.0) << "above the face";
  EXPECT_DOUBLE_EQ(segment_triangle_distance2({-1, -1, 0}, {-3, -3, 0}, tri), 2.0) << "in the plane, past a corner";
  EXPECT_EQ(segment_triangle_distance2({1, 1, 0}, {1, 2, 0}, tri), 0.0) << "in the plane, inside";
  EXPECT_DOUBLE_EQ(segment_triangle_distance2({5, 5, -1}, {5, 5, 1}, tri), 18.0) << "beside the hypotenuse";
  const Triangle<double> needle{{{0, 0, 0}, {2, 0, 0}, {4, 0, 0}}};
  EXPECT_EQ(segment_triangle_distance2({1, -1, 3}, {1, 1, 3}, needle), 9.0) << "a triangle of zero area: its edges";
}

WorldCapsule capsule(Vec3<double> a, Vec3<double> b, double r) { return {a, b, r}; }

TEST(Capsules, CapsulesMeetWhereTheirSurfacesDo) {
  const WorldCapsule upright = capsule({0, -1, 0}, {0, 1, 0}, 0.5);
  EXPECT_TRUE(capsules_meet_double(upright, capsule({1, -1, 0}, {1, 1, 0}, 0.5))) << "side by side, touching";
  EXPECT_FALSE(capsules_meet_double(upright, capsule({1.001, -1, 0}, {1.001, 1, 0}, 0.5)));
  EXPECT_TRUE(capsules_meet_double(upright, capsule({0, 2, 0}, {0, 3, 0}, 0.5))) << "end on end, touching";
  EXPECT_FALSE(capsules_meet_double(upright, capsule({0, 2.25, 0}, {0, 3, 0}, 0.25)));
  EXPECT_TRUE(capsules_meet_double(upright, capsule({-1, 0, 0.5}, {1, 0, 0.5}, 0.25))) << "crossed, overlapping";
  // Strictly inside: no surface contact, in either order.
  const WorldCapsule big = capsule({0, -3, 0}, {0, 3, 0}, 2);
  EXPECT_FALSE(capsules_meet_double(upright, big));
  EXPECT_FALSE(capsules_meet_double(big, upright));
  EXPECT_TRUE(capsules_meet_double(capsule({1.5, -1, 0}, {1.5, 1, 0}, 0.5), big)) << "inside, touching from within";
  EXPECT_TRUE(capsules_meet_double(capsule({0, 4, 0}, {0, 4.5, 0}, 1), big)) << "poking out of the end";
  EXPECT_FALSE(capsules_meet_double(capsule({0, 3.5, 0}, {0, 4, 0}, 0.25), big)) << "inside the end's ball";
}

// A capsule of zero length is a sphere: the rule is sphere_contact.hpp's, bit for bit, and it is
// neither always nor never met on the sample.
TEST(Capsules, AZeroLengthCapsuleIsASphere) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> radius(0.1, 2);
  int met = 0;
  constexpr int kTrials = 20000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const Vec3<double> c1 = random_point(rng, 1.5), c2 = random_point(rng, 1.5);
    const double r1 = radius(rng), r2 = radius(rng);
    const bool sphere = spheres_meet_double(c1, r1, c2, r2);
    ASSERT_EQ(capsules_meet_double(capsule(c1, c1, r1), capsule(c2, c2, r2)), sphere) << trial;
    met += sphere;
  }
  EXPECT_GT(met, kTrials / 5);
  EXPECT_LT(met, kTrials * 4 / 5);
}

WorldBox box_at(double half, Vec3<double> at) { return {at, Mat3<double>::identity(), {half, half, half}}; }

TEST(Capsules, ACapsuleMeetsABoxWhereTheirSurfacesDo) {
  const WorldBox unit = box_at(1, {0, 0, 0});
  EXPECT_TRUE(capsule_meets_box_double(capsule({1.5, -3, 0}, {1.5, 3, 0}, 0.5), unit)) << "along a face, touching";
  EXPECT_FALSE(capsule_meets_box_double(capsule({1.6, -3, 0}, {1.6, 3, 0}, 0.5), unit));
  EXPECT_TRUE(capsule_meets_box_double(capsule({-3, 0, 0}, {3, 0, 0}, 0.1), unit)) << "through the box";
  EXPECT_FALSE(capsule_meets_box_double(capsule({0, -0.5, 0}, {0, 0.5, 0}, 0.25), unit)) << "strictly inside the box";
  EXPECT_TRUE(capsule_meets_box_double(capsule({0, -0.5, 0}, {0, 0.5, 0}, 0.5), unit)) << "inside, touching two faces";
  EXPECT_FALSE(capsule_meets_box_double(capsule({0, -1, 0}, {0, 1, 0}, 2), unit)) << "the box strictly inside";
  EXPECT_TRUE(capsule_meets_box_double(capsule({0, -1, 0}, {0, 1, 0}, 1.2), unit)) << "cutting the box's edges";
  // Beside an edge: the segment runs along z, 1 past the edge at (1, 1) diagonally.
  const double past = 1 + 1 / std::sqrt(2.0);
  EXPECT_TRUE(capsule_meets_box_double(capsule({past, past, -3}, {past, past, 3}, 1.0001), unit));
  EXPECT_FALSE(capsule_meets_box_double(capsule({past, past, -3}, {past, past, 3}, 0.9999), unit));
}

// The box's mesh is the box: a capsule meets the box iff it meets the box's 12 triangles, two
// independent routes (solid and containment rules, and each triangle's surface rule), on random
// capsules and turned boxes, where neither is within a rounding margin of a boundary.
TEST(Capsules, TheBoxRuleIsTheBoxTrianglesRule) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> radius(0.05, 1.5), angle(0, 6.28318);
  const Mesh cube = make_cube(1);
  int met = 0, compared = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    const Pose pose = make_similarity_pose(random_rotation(9, uint64_t(trial)), 1.0, random_point(rng, 0.5));
    AnalyticShape shape;
    shape.kind = AnalyticShape::Kind::Box;
    shape.half = {1, 1, 1};
    const WorldBox box = world_box(shape, pose);
    const WorldCapsule c = capsule(random_point(rng, 2.5), random_point(rng, 2.5), radius(rng));
    // Margins from each boundary: the distance to the box, the ends' room inside, the corners' reach.
    const double r = c.radius;
    const Vec3<double> p0 = in_box_frame(box, c.a), p1 = in_box_frame(box, c.b);
    double margin = std::fabs(std::sqrt(segment_box_distance2(p0, p1, box.half)) - r);
    for (int k = 0; k < 3; ++k)
      margin = std::min({margin, std::fabs(1 - std::fabs(p0[k]) - r), std::fabs(1 - std::fabs(p1[k]) - r)});
    for (int k = 0; k < 8; ++k)
      margin = std::min(margin, std::fabs(std::sqrt(point_segment_distance2(box_corner(box, k), c.a, c.b)) - r));
    if (margin < 1e-9) continue;
    uint64_t tested = 0;
    const bool by_triangles = capsule_meets_mesh_double(capsule_in_model_frame(c, pose), cube, tested);
    ASSERT_EQ(capsule_meets_box_double(c, box), by_triangles) << trial;
    met += by_triangles;
    ++compared;
  }
  EXPECT_GT(compared, 4000);
  EXPECT_GT(met, compared / 5);
  EXPECT_LT(met, compared * 4 / 5);
}

TEST(Capsules, ACapsuleMeetsAMeshWhereItsSurfaceMeetsATriangle) {
  const Mesh sphere = make_uv_sphere(200, 1.0);
  uint64_t tested = 0;
  EXPECT_FALSE(capsule_meets_mesh_double(capsule({0, -0.3, 0}, {0, 0.3, 0}, 0.2), sphere, tested))
      << "inside the mesh, no contact";
  EXPECT_TRUE(capsule_meets_mesh_double(capsule({0, -0.3, 0}, {0, 2, 0}, 0.2), sphere, tested)) << "through it";
  EXPECT_FALSE(capsule_meets_mesh_double(capsule({0, -0.3, 0}, {0, 0.3, 0}, 3), sphere, tested))
      << "the mesh strictly inside";
  EXPECT_TRUE(capsule_meets_mesh_double(capsule({0, 0, 0}, {0, 0, 0}, 1.0), sphere, tested))
      << "the mesh's vertices on the capsule's surface";
  EXPECT_FALSE(capsule_meets_mesh_double(capsule({2, -1, 0}, {2, 1, 0}, 0.99), sphere, tested));
  EXPECT_TRUE(capsule_meets_mesh_double(capsule({2, -1, 0}, {2, 1, 0}, 1.0), sphere, tested)) << "touching a vertex";
  EXPECT_GT(tested, 0u);
}

// How far a capsule's tessellation lies inside it: radius minus the least distance of its triangles
// from the segment. The mesh's vertices are on the surface, and its convex triangles between
// radius - error and radius from the segment.
double capsule_error(const Mesh& mesh, const AnalyticShape& c) {
  const Vec3<double> a = c.center - Vec3<double>{0, c.half_length, 0}, b = c.center + Vec3<double>{0, c.half_length, 0};
  double nearest = c.radius;
  for (const Triangle<double>& t : mesh) {
    nearest = std::min(nearest, std::sqrt(segment_triangle_distance2(a, b, t)));
    for (const auto& v : t.v) EXPECT_NEAR(std::sqrt(point_segment_distance2(v, a, b)), c.radius, 1e-12 * c.radius);
  }
  return c.radius - nearest;
}

TEST(Capsules, TheTessellationErrorShrinksWithItsTriangles) {
  double last = 1;
  for (std::size_t triangles : {24u, 48u, 200u, 1000u}) {
    const nlohmann::json spec = {{"generator", "capsule"},
                                 {"triangles", triangles},
                                 {"radius", 0.5},
                                 {"half_length", 0.5},
                                 {"shape", "capsule"}};
    const Mesh mesh = mesh_from_spec(spec, "test", "");
    EXPECT_NEAR(double(mesh.size()), double(triangles), 0.05 * double(triangles)) << "about the count asked for";
    const AnalyticShape c = analytic_shape_of_spec(spec, "test");
    const double error = capsule_error(mesh, c) / c.radius;
    EXPECT_GT(error, 0);
    EXPECT_LT(error, last);
    last = error;
    RecordProperty("error_over_radius_at_" + std::to_string(triangles), std::to_string(error));
  }
  EXPECT_LT(last, 0.02);
}

struct Tally {
  std::size_t capsule_pairs = 0, hits = 0, oracle_hits = 0, in_bands = 0, differ = 0;
};

// The nearest a capsule pair comes to a boundary of the rule (touching, or one just inside the
// other), from independently computed distances.
double boundary_margin(const WorldCapsule& c, const AnalyticShape& other, const Pose& pose, const Mesh& mesh) {
  using Kind = AnalyticShape::Kind;
  const double r = c.radius;
  if (other.kind == Kind::Capsule || other.kind == Kind::Sphere) {
    const WorldCapsule d = world_capsule(other, pose);
    double margin = std::fabs(std::sqrt(segment_segment_distance2(c.a, c.b, d.a, d.b)) - (r + d.radius));
    for (const auto& [inner, outer] : {std::pair{c, d}, std::pair{d, c}}) {
      const double far = std::sqrt(std::max(point_segment_distance2(inner.a, outer.a, outer.b),
                                            point_segment_distance2(inner.b, outer.a, outer.b)));
      margin = std::min(margin, std::fabs(far - (outer.radius - inner.radius)));
    }
    return margin;
  }
  if (other.kind == Kind::Box) {
    const WorldBox box = world_box(other, pose);
    const Vec3<double> p0 = in_box_frame(box, c.a), p1 = in_box_frame(box, c.b);
    double margin = std::fabs(std::sqrt(segment_box_distance2(p0, p1, box.half)) - r);
    for (int k = 0; k < 3; ++k)
      margin = std::min(
          {margin, std::fabs(box.half[k] - std::fabs(p0[k]) - r), std::fabs(box.half[k] - std::fabs(p1[k]) - r)});
    for (int k = 0; k < 8; ++k)
      margin = std::min(margin, std::fabs(std::sqrt(point_segment_distance2(box_corner(box, k), c.a, c.b)) - r));
    return margin;
  }
  const WorldCapsule m = capsule_in_model_frame(c, pose);
  double nearest = 1e300, farthest = 0;
  for (const Triangle<double>& t : mesh) {
    nearest = std::min(nearest, std::sqrt(segment_triangle_distance2(m.a, m.b, t)));
    for (const auto& v : t.v) farthest = std::max(farthest, std::sqrt(point_segment_distance2(v, m.a, m.b)));
  }
  return pose.scale * std::min(std::fabs(nearest - m.radius), std::fabs(farthest - m.radius));
}

// Brute force's candidates with a capsule in them, decided by `shapes` in double and by the exact
// oracle on the tessellations. A capsule's or sphere's tessellation lies within e (its error,
// scaled) inside it, a box's and a mesh's is themselves (e = 0): a pair farther than e1 + e2 plus a
// rounding margin from every boundary of the rule is decided the same by both.
Tally compare_with_tessellation(const Replay& replay) {
  const SceneGeometry& g = replay.geometry;
  using Kind = AnalyticShape::Kind;
  std::vector<double> error(g.meshes.size(), 0.0);
  for (std::size_t m = 0; m < g.meshes.size(); ++m) {
    const AnalyticShape s = g.shape_of_mesh(m);
    if (s.kind == Kind::Capsule || s.kind == Kind::Sphere) error[m] = capsule_error(g.meshes[m], s);
  }
  const RunResult shapes = run_replay(replay, config(kReferenceBroad, "shapes"));
  const RunResult oracle = run_replay(replay, config(kReferenceBroad, kReferenceNarrow, Precision::Exact));
  auto broad = find_broad(kReferenceBroad).make({});
  broad->prepare(g);
  Tally out;
  std::vector<Pair> candidates;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    const std::span<const Pose> poses = replay.frame(f);
    broad->find_pairs(poses, candidates);
    for (const Pair& p : candidates) {
      const bool hit = std::binary_search(shapes.frames[f].begin(), shapes.frames[f].end(), p);
      const bool oracle_hit = std::binary_search(oracle.frames[f].begin(), oracle.frames[f].end(), p);
      uint32_t i = p.i, j = p.j;
      if (g.shape_of_mesh(g.object_mesh[i]).kind != Kind::Capsule) std::swap(i, j);
      const AnalyticShape a = g.shape_of_mesh(g.object_mesh[i]), b = g.shape_of_mesh(g.object_mesh[j]);
      if (a.kind != Kind::Capsule) continue;
      ++out.capsule_pairs;
      out.hits += hit;
      out.oracle_hits += oracle_hit;
      const double e = poses[i].scale * error[g.object_mesh[i]] + poses[j].scale * error[g.object_mesh[j]];
      const WorldCapsule c = world_capsule(a, poses[i]);
      const double margin = boundary_margin(c, b, poses[j], g.meshes[g.object_mesh[j]]);
      const double rounding = 1e-9 * (1 + max_abs(c.a) + c.radius);
      const bool in_band = margin <= e + rounding;
      out.in_bands += in_band;
      out.differ += hit != oracle_hit;
      if (!in_band) {
        EXPECT_EQ(hit, oracle_hit) << "frame " << f << " pair " << p.i << "," << p.j << " margin " << margin << " e "
                                   << e;
      }
    }
  }
  return out;
}

// Capsules of many sizes among analytic spheres, boxes and convex polytopes and plain meshes (tori).
SceneDescription capsule_crowd(uint64_t seed, std::size_t objects, bool analytic_spheres = true) {
  SceneDescription scene = test::random_scene(seed, objects, test::test_frames(4), 2.5);
  if (analytic_spheres) scene.mesh_specs[0]["shape"] = "sphere";
  scene.mesh_specs[1]["shape"] = "box";
  // The blobs become convex polytopes (their mesh is the polytope: no tessellation error).
  scene.mesh_specs[3] = {{"generator", "polytope"}, {"triangles", 48}, {"seed", seed % 100}, {"shape", "convex"}};
  scene.meshes[3] = mesh_from_spec(scene.mesh_specs[3], "test", "");
  const nlohmann::json capsule_spec = {
      {"generator", "capsule"}, {"triangles", 200}, {"radius", 0.4}, {"half_length", 0.6}, {"shape", "capsule"}};
  const nlohmann::json short_spec = {
      {"generator", "capsule"}, {"triangles", 80}, {"radius", 0.7}, {"half_length", 0.1}, {"shape", "capsule"}};
  scene.mesh_specs.push_back(capsule_spec);
  scene.mesh_specs.push_back(short_spec);
  for (std::size_t m = scene.meshes.size(); m < scene.mesh_specs.size(); ++m)
    scene.meshes.push_back(mesh_from_spec(scene.mesh_specs[m], "test", ""));
  // Half the objects capsules, of scales from 0.3 to 2.5: small ones inside large ones too.
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (i % 2 == 0) {
      scene.objects[i].mesh = uint32_t(4 + (i / 2) % 2);
      scene.objects[i].scale = 0.3 + 2.2 * uniform(seed, i, 77);
    }
  return scene;
}

TEST(Capsules, CapsulesAgreeWithTheirTessellationAwayFromItsError) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(capsule_crowd(seed, 240));
  const Tally t = compare_with_tessellation(replay);
  EXPECT_GT(t.capsule_pairs, 200u);
  EXPECT_GT(t.hits, 50u);
  EXPECT_GT(t.oracle_hits, 50u);
  // The bands are thin: most pairs are decided away from them, and the answers differ on few.
  EXPECT_LT(t.in_bands, t.capsule_pairs / 4);
  EXPECT_LE(t.differ, t.in_bands);
  RecordProperty("tally", "capsule candidates " + std::to_string(t.capsule_pairs) + ", in the bands " +
                              std::to_string(t.in_bands) + ", shapes " + std::to_string(t.hits) + ", oracle " +
                              std::to_string(t.oracle_hits) + ", differing " + std::to_string(t.differ));
}

// The capsule candidates on which two runs differ though the pair is farther than rounding from
// every boundary of the rule (0 where they are the same rule in different arithmetic), and the
// capsule candidates.
std::pair<std::size_t, std::size_t> differences_past_rounding(const Replay& replay, const RunResult& x,
                                                              const RunResult& y) {
  const SceneGeometry& g = replay.geometry;
  using Kind = AnalyticShape::Kind;
  auto broad = find_broad(kReferenceBroad).make({});
  broad->prepare(g);
  std::size_t differ = 0, pairs = 0;
  std::vector<Pair> candidates;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    const std::span<const Pose> poses = replay.frame(f);
    broad->find_pairs(poses, candidates);
    for (const Pair& p : candidates) {
      uint32_t i = p.i, j = p.j;
      if (g.shape_of_mesh(g.object_mesh[i]).kind != Kind::Capsule) std::swap(i, j);
      const AnalyticShape a = g.shape_of_mesh(g.object_mesh[i]), b = g.shape_of_mesh(g.object_mesh[j]);
      if (a.kind != Kind::Capsule) continue;
      ++pairs;
      const bool in_x = std::binary_search(x.frames[f].begin(), x.frames[f].end(), p);
      const bool in_y = std::binary_search(y.frames[f].begin(), y.frames[f].end(), p);
      const WorldCapsule c = world_capsule(a, poses[i]);
      const double margin = boundary_margin(c, b, poses[j], g.meshes[g.object_mesh[j]]);
      if (in_x != in_y && margin > 1e-9 * (1 + max_abs(c.a) + c.radius)) ++differ;
    }
  }
  return {differ, pairs};
}

// Filtered and exact decide capsule pairs in exact rationals: the same answers in both, and
// double's wherever a pair is not within rounding of touching or containment.
TEST(Capsules, FilteredAndExactDecideTheCapsulesInExactRationals) {
  const Replay replay = record(capsule_crowd(3, 160));
  const RunResult exact = run_replay(replay, config(kReferenceBroad, "shapes", Precision::Exact));
  const RunResult filtered = run_replay(replay, config(kReferenceBroad, "shapes", Precision::Filtered));
  const RunResult in_double = run_replay(replay, config(kReferenceBroad, "shapes"));
  const std::size_t hits = test::total_pairs(exact);
  EXPECT_GT(hits, 50u);
  EXPECT_TRUE(filtered.frames == exact.frames);
  EXPECT_GT(exact.counters.escalated_tests, 0u);
  const auto [differ, pairs] = differences_past_rounding(replay, exact, in_double);
  EXPECT_GT(pairs, 100u);
  EXPECT_EQ(differ, 0u);
}

TEST(Capsules, TheExactRuleAtTouching) {
  // Closest at a third of the first segment (no double), 1 apart: touching at radii summing to 1.
  const Vec3<double> a0{0, 0, 0}, a1{3, 0, 0}, b0{1, 1, 1}, b1{1, 1, -1};
  EXPECT_TRUE(exact_capsules_meet(a0, a1, 0.5, b0, b1, 0.5));
  EXPECT_FALSE(exact_capsules_meet(a0, a1, 0.5, b0, b1, std::nextafter(0.5, 0.0)));
  EXPECT_FALSE(exact_capsules_meet({0, -0.5, 0}, {0, 0.5, 0}, 0.25, {0, -3, 0}, {0, 3, 0}, 2)) << "strictly inside";
  EXPECT_TRUE(exact_capsules_meet({0.25, -0.5, 0}, {0.25, 0.5, 0}, 0.25, {0, -3, 0}, {0, 3, 0}, 0.5))
      << "inside, touching from within";
  EXPECT_TRUE(exact_capsules_meet(a0, a0, 1, {2, 0, 0}, {2, 0, 0}, 1)) << "two spheres touching";
  const Triangle<double> t{{{0, 0, 0}, {3, 0, 0}, {0, 3, 0}}};
  EXPECT_TRUE(exact_capsule_meets_triangle({1, 1, 0.25}, {1, 1, 5}, 0.25, t)) << "an end's ball on the face";
  EXPECT_FALSE(exact_capsule_meets_triangle({1, 1, 0.25}, {1, 1, 5}, std::nextafter(0.25, 0.0), t));
  EXPECT_TRUE(exact_capsule_meets_triangle({-1, 1, 2}, {1, 1, -2}, 0.01, t)) << "through the face";
  EXPECT_FALSE(exact_capsule_meets_triangle({1, 1, 0}, {1, 1, 0}, 10, t)) << "the triangle strictly inside";
}

// `spheres` decides the pairs of capsules and spheres as `shapes` does, and leaves every pair with a
// box, a polytope or a mesh to obb-tree (gpu-spheres mirrors it on the device).
TEST(Capsules, SpheresDecidesCapsulesAndSpheresAndLeavesTheRestToTheObbTree) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(capsule_crowd(seed, 160));
  const SceneGeometry& g = replay.geometry;
  using Kind = AnalyticShape::Kind;
  for (Precision p : {Precision::Double, Precision::Exact}) {
    const RunResult spheres = run_replay(replay, config(kReferenceBroad, "spheres", p));
    const RunResult shapes = run_replay(replay, config(kReferenceBroad, "shapes", p));
    const RunResult meshes = run_replay(replay, config(kReferenceBroad, "obb-tree", p));
    auto broad = find_broad(kReferenceBroad).make({});
    broad->prepare(g);
    std::size_t round = 0, rest = 0;
    std::vector<Pair> candidates;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      broad->find_pairs(replay.frame(f), candidates);
      for (const Pair& pair : candidates) {
        const Kind a = g.shape_of_mesh(g.object_mesh[pair.i]).kind, b = g.shape_of_mesh(g.object_mesh[pair.j]).kind;
        const bool both_round = (a == Kind::Sphere || a == Kind::Capsule) && (b == Kind::Sphere || b == Kind::Capsule);
        const RunResult& expected = both_round ? shapes : meshes;
        (both_round ? round : rest) += 1;
        EXPECT_EQ(std::binary_search(spheres.frames[f].begin(), spheres.frames[f].end(), pair),
                  std::binary_search(expected.frames[f].begin(), expected.frames[f].end(), pair))
            << to_string(p) << " frame " << f << " pair " << pair.i << "," << pair.j;
      }
    }
    EXPECT_GT(round, 50u);
    EXPECT_GT(rest, 50u);
  }
}

// A capsule of zero length is decided as the sphere it is: the same pairs as the scene's spheres.
TEST(Capsules, ZeroLengthCapsulesGiveTheSpheresPairs) {
  BrownianOptions o;
  o.objects = 300;
  o.density = 0.3;
  o.frames = test::test_frames(4);
  o.seed = 4;
  o.mesh_spec = nlohmann::json{{"generator", "sphere"}, {"triangles", 80}, {"radius", 1.0}, {"shape", "sphere"}};
  SceneDescription spheres = make_brownian(o);
  for (std::size_t i = 0; i < spheres.objects.size(); ++i) spheres.objects[i].scale *= 0.3 + 1.4 * uniform(8, i, 0);
  SceneDescription capsules = spheres;
  capsules.mesh_specs[0] = {
      {"generator", "capsule"}, {"triangles", 80}, {"radius", 1.0}, {"half_length", 0.0}, {"shape", "capsule"}};
  capsules.meshes[0] = mesh_from_spec(capsules.mesh_specs[0], "test", "");
  const Replay a = record(spheres), b = record(capsules);
  ASSERT_EQ(a.poses.size(), b.poses.size());
  const RunResult as_spheres = run_replay(a, config(kReferenceBroad, "shapes"));
  const RunResult as_capsules = run_replay(b, config(kReferenceBroad, "shapes"));
  const std::size_t hits = test::total_pairs(as_spheres);
  EXPECT_GT(hits, 30u);
  EXPECT_EQ(as_capsules.frames, as_spheres.frames);
  EXPECT_EQ(as_capsules.counters.triangle_tests, 0u);
}

TEST(Capsules, SceneJsonReadsTheCapsuleAndNamesBadInput) {
  const nlohmann::json spec = {{"generator", "capsule"}, {"radius", 0.25}, {"half_length", 1.5}, {"shape", "capsule"}};
  const nlohmann::json doc = {{"meshes", {spec}}, {"objects", {{{"mesh", 0}}}}};
  const SceneDescription scene = parse_scene_json(doc, "test", "", mesh_from_spec);
  const SceneGeometry g = scene.geometry();
  ASSERT_EQ(g.shapes.size(), 1u);
  EXPECT_EQ(g.shapes[0].kind, AnalyticShape::Kind::Capsule);
  EXPECT_EQ(g.shapes[0].radius, 0.25);
  EXPECT_EQ(g.shapes[0].half_length, 1.5);
  EXPECT_EQ(parse_scene_json(scene_to_json(scene), "again", "", mesh_from_spec).geometry().shapes[0].half_length, 1.5);
  nlohmann::json bad = spec;
  bad["radius"] = -1;
  test::expect_scene_mesh_error(bad, ".radius: must be a positive number");
  bad = spec;
  bad["half_length"] = -0.5;
  test::expect_scene_mesh_error(bad, ".half_length: must not be negative");
  bad = spec;
  bad.erase("half_length");
  test::expect_scene_mesh_error(bad, "a capsule needs \"half_length\"");
  bad = spec;
  bad.erase("radius");
  test::expect_scene_mesh_error(bad, "a capsule needs \"radius\"");
  bad = spec;
  bad["generator"] = "sphere";
  test::expect_scene_mesh_error(bad, "needs the capsule generator");
}

}  // namespace
}  // namespace collide
