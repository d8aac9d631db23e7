// Analytic convex polytopes: the exact convexity check on meshes that are and are not convex, the
// polytope rules against the boxes' rules and against the polytopes' own triangles (a polytope is
// its mesh exactly), Brownian polytopes among boxes and meshes against obb-tree and the exact
// oracle, `--model auto` finding them, and bad scene input.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "collide/convex.hpp"
#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/scene_description.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "pipeline/model.hpp"
#include "strategies/narrow/spheres/convex_contact.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;

ConvexPolytope polytope_of(const Mesh& mesh) {
  std::string why;
  std::optional<ConvexPolytope> p = convex_polytope_of_mesh(mesh, why);
  EXPECT_TRUE(p.has_value()) << why;
  return p ? *p : ConvexPolytope{};
}

std::string why_not(const Mesh& mesh) {
  std::string why;
  EXPECT_FALSE(convex_polytope_of_mesh(mesh, why).has_value());
  return why;
}

TEST(Convex, TheCheckTakesConvexMeshesAndNamesWhatOthersLack) {
  const ConvexPolytope cube = polytope_of(make_cube(1));
  EXPECT_EQ(cube.vertices.size(), 8u);
  EXPECT_EQ(cube.normals.size(), 6u) << "coplanar triangles make one face";
  EXPECT_EQ(cube.edges.size(), 12u) << "a face's diagonals are no edges";
  for (std::size_t f = 0; f < cube.normals.size(); ++f) {
    EXPECT_DOUBLE_EQ(dot(cube.normals[f], cube.normals[f]), 1.0);
    EXPECT_DOUBLE_EQ(cube.offsets[f], 1.0) << "outward, through the face";
  }
  for (std::size_t triangles : {24u, 60u, 100u}) {
    const Mesh mesh = make_polytope(triangles, 1.0, 7);
    EXPECT_EQ(mesh.size(), triangles);
    EXPECT_EQ(polytope_of(mesh).normals.size(), triangles);
  }
  // A UV sphere's quads are planar only before rounding: the exact check finds a rounded vertex a
  // hair (a volume of 1e-18) beyond a triangle's plane, and the mesh is no polytope.
  EXPECT_NE(why_not(make_uv_sphere(24, 1.0)).find("outer side"), std::string::npos);
  EXPECT_NE(why_not(make_torus(200, 1.0, 0.3)).find("not of a sphere's topology"), std::string::npos);
  EXPECT_NE(why_not(make_blob(200, 1.0, 0.4, 3)).find("outer side"), std::string::npos);
  Mesh open = make_cube(1);
  open.pop_back();
  EXPECT_NE(why_not(open).find("an edge of 1 triangles"), std::string::npos);
  Mesh two = make_cube(1);
  for (Triangle<double> t : make_cube(1)) {
    for (auto& v : t.v) v = v + Vec3<double>{5, 0, 0};
    two.push_back(t);
  }
  EXPECT_NE(why_not(two).find("topology"), std::string::npos) << "two cubes are two surfaces";
  // A cube with one corner pushed inward: still closed, no longer convex.
  Mesh dented = make_cube(1);
  for (Triangle<double>& t : dented)
    for (auto& v : t.v)
      if (v == Vec3<double>{1, 1, 1}) v = {0.5, 0.5, 0.5};
  EXPECT_NE(why_not(dented).find("outer side"), std::string::npos);
  Mesh flat = make_cube(1);
  flat[0].v[2] = flat[0].v[1];
  EXPECT_NE(why_not(flat).find("zero area"), std::string::npos);
}

ConvexPolytope cube_polytope() { return polytope_of(make_cube(1)); }

PlacedPolytope placed_cube(double half, Vec3<double> at, const Mat3<double>& rotation) {
  const ConvexPolytope cube = cube_polytope();
  PlacedPolytope out;
  place(cube,
        relative_map(make_similarity_pose(Mat3<double>::identity(), 1.0, {0, 0, 0}),
                     make_similarity_pose(rotation, half, at)),
        out);
  return out;
}

// Cubes as polytopes decide as box_contact.hpp decides the boxes, on random turned cubes of many
// sizes where neither rule is within rounding of touching or containment.
TEST(Convex, CubesAsPolytopesMeetWhereTheBoxesDo) {
  const ConvexPolytope unit = cube_polytope();
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> size(0.1, 2), at(-2.5, 2.5);
  int met = 0;
  constexpr int kTrials = 4000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const double half = size(rng);
    const Vec3<double> centre{at(rng), at(rng), at(rng)};
    const Mat3<double> rotation = random_rotation(4, uint64_t(trial));
    const PlacedPolytope other = placed_cube(half, centre, rotation);
    const WorldBox a{{0, 0, 0}, Mat3<double>::identity(), {1, 1, 1}};
    const WorldBox b{centre, rotation, {half, half, half}};
    const bool boxes = boxes_meet_double(a, b);
    ASSERT_EQ(polytopes_meet_double(unit, other), boxes) << trial;
    ASSERT_EQ(polytopes_meet_double(other, unit), boxes) << trial << " (the other order)";
    met += boxes;
  }
  EXPECT_GT(met, kTrials / 5);
  EXPECT_LT(met, kTrials * 4 / 5);
  EXPECT_TRUE(polytopes_meet_double(unit, placed_cube(1, {2, 0, 0}, Mat3<double>::identity()))) << "face on face";
  EXPECT_FALSE(polytopes_meet_double(unit, placed_cube(1, {2.001, 0, 0}, Mat3<double>::identity())));
  EXPECT_FALSE(polytopes_meet_double(unit, placed_cube(0.5, {0.2, 0, 0}, Mat3<double>::identity())))
      << "strictly inside: no surface contact";
  EXPECT_TRUE(polytopes_meet_double(unit, placed_cube(0.5, {0.5, 0, 0}, Mat3<double>::identity())))
      << "inside, touching the face from within";
}

// GJK's search only shortens the test: on random polytopes of 24 to 100 faces at every distance
// from apart through touching (gaps down to 1e-9 of the radii) to nested, the search's answer is the
// vertices' and axes' alone, pair by pair; and the search proves most of the apart pairs itself.
TEST(Convex, TheSearchGivesTheAxesAnswers) {
  std::vector<ConvexPolytope> polytopes;
  for (int faces : {24, 48, 76, 100})
    polytopes.push_back(
        polytope_of(mesh_from_spec({{"generator", "polytope"}, {"triangles", faces}, {"seed", faces}}, "test", "")));
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0, 1);
  PlacedPolytope placed;
  int met = 0, apart = 0, proved_apart = 0;
  constexpr int kTrials = 3000;
  for (int trial = 0; trial < kTrials; ++trial) {
    const ConvexPolytope& a = polytopes[trial % 4];
    const ConvexPolytope& b = polytopes[(trial / 4) % 4];
    RelativeMap m;
    m.rotation = random_rotation(6, uint64_t(trial));
    m.scale = trial % 7 == 0 ? 0.3 : 1.0;  // some small enough to lie inside
    m.linear = m.scale * m.rotation;
    Vec3<double> direction = m.rotation * Vec3<double>{1, 0, 0};
    // Along the direction, the distance at which b's solid first touches a's (bisected on the axes'
    // test), then a gap or an overlap from it: relative 10^-9 to 1, either side.
    const double reach = a.radius + m.scale * b.radius;
    const auto at = [&](double t) {
      m.translation = a.center + t * direction - m.linear * b.center;
      place(b, m, placed);
      return polytopes_meet_by_axes(HostPolytope<ConvexPolytope>{a}, HostPolytope<PlacedPolytope>{placed},
                                    1e-12 * reach, false);
    };
    double near = 0, far = reach;
    for (int k = 0; k < 44; ++k) (at(0.5 * (near + far)) ? near : far) = 0.5 * (near + far);
    const double offset = std::pow(10.0, -9 * unit(rng)) * reach * (trial % 2 ? 1 : -1);
    const double t = trial % 11 == 0 ? reach * unit(rng) * 0.2 : far + offset;
    const bool by_axes = at(t);
    const bool with_search = polytopes_meet(HostPolytope<ConvexPolytope>{a}, HostPolytope<PlacedPolytope>{placed});
    ASSERT_EQ(with_search, by_axes) << "trial " << trial << " at " << t << " of the touching " << far;
    met += by_axes;
    if (!by_axes) {
      ++apart;
      const SeparationSearch found = search_separation(HostPolytope<ConvexPolytope>{a},
                                                       HostPolytope<PlacedPolytope>{placed}, kSeparatingSteps,
                                                       kOverlapMargin * reach);
      proved_apart += found.apart && apart_along(HostPolytope<ConvexPolytope>{a}, HostPolytope<PlacedPolytope>{placed},
                                                 found.axis, 1e-12 * reach);
    }
  }
  EXPECT_GT(met, kTrials / 5);
  EXPECT_GT(apart, kTrials / 5);
  EXPECT_GT(proved_apart, apart / 2) << "the search proved " << proved_apart << " of " << apart << " apart pairs";
}

// A polytope against a sphere or a capsule by the solid rule, and the same capsule against the
// polytope's triangles by the surface rule: two routes, the same answer wherever the pair is not
// within rounding of the surface rule's boundaries (a triangle at the radius, a vertex at it).
TEST(Convex, CapsulesAndSpheresMeetAPolytopeWhereTheyMeetItsTriangles) {
  const ConvexPolytope p = polytope_of(make_polytope(60, 1.0, 3));
  std::mt19937_64 rng(6);
  std::uniform_real_distribution<double> at(-2, 2), radius(0.05, 1.5);
  int met = 0, compared = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    const Vec3<double> a{at(rng), at(rng), at(rng)};
    const Vec3<double> b = trial % 3 == 0 ? a : Vec3<double>{at(rng), at(rng), at(rng)};  // a third spheres
    const WorldCapsule c{a, b, radius(rng)};
    double nearest = 1e300, farthest = 0;
    for (const Triangle<double>& t : p.triangles) nearest = std::min(nearest, segment_triangle_distance2(a, b, t));
    for (const Vec3<double>& v : p.vertices) farthest = std::max(farthest, point_segment_distance2(v, a, b));
    const double margin = std::min(std::fabs(std::sqrt(nearest) - c.radius), std::fabs(std::sqrt(farthest) - c.radius));
    if (margin < 1e-9) continue;
    uint64_t tested = 0;
    const bool by_triangles = capsule_meets_mesh_double(c, p.triangles, tested);
    ASSERT_EQ(polytope_meets_capsule_double(p, c), by_triangles) << trial;
    met += by_triangles;
    ++compared;
  }
  EXPECT_GT(compared, 3900);
  EXPECT_GT(met, compared / 5);
  EXPECT_LT(met, compared * 4 / 5);
  const WorldCapsule inside{{0, -0.1, 0}, {0, 0.1, 0}, 0.1};
  EXPECT_FALSE(polytope_meets_capsule_double(p, inside)) << "a capsule strictly inside";
  EXPECT_FALSE(polytope_meets_capsule_double(p, {{0, 0, 0}, {0, 0, 0}, 5.0})) << "the polytope strictly inside";
}

// Polytopes of 24 and 100 faces, of many sizes, among boxes and plain meshes (tori, blobs): `shapes`
// gives obb-tree's pairs (a polytope's and a box's mesh are themselves), and in filtered and exact
// the oracle's; it decides the polytope and box pairs without a triangle test.
TEST(Convex, PolytopesGiveTheirMeshesAnswers) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::polytope_crowd(seed, 240));
  ASSERT_EQ(replay.geometry.shape_of_mesh(4).kind, AnalyticShape::Kind::Convex);
  const RunResult meshes = run_replay(replay, config(kReferenceBroad, "obb-tree"));
  const RunResult polytopes = run_replay(replay, config(kReferenceBroad, "shapes"));
  const std::size_t hits = test::total_pairs(meshes);
  ASSERT_GT(hits, 100u);
  EXPECT_TRUE(polytopes.frames == meshes.frames);
  EXPECT_TRUE(polytopes.frames == run_replay(replay, test::reference_config(Precision::Exact)).frames);
  EXPECT_TRUE(run_replay(replay, config(kReferenceBroad, "shapes", Precision::Exact)).frames ==
              run_replay(replay, config(kReferenceBroad, "obb-tree", Precision::Exact)).frames);

  // Polytopes and boxes only: every pair decided on the shapes, none by triangles.
  SceneDescription only = test::polytope_crowd(seed, 240);
  for (ObjectState& o : only.objects)
    if (o.mesh == 2 || o.mesh == 3) o.mesh = 0;
  const Replay shapes_only = record(only);
  const RunResult decided = run_replay(shapes_only, config(kReferenceBroad, "shapes"));
  EXPECT_EQ(decided.counters.triangle_tests, 0u);
  EXPECT_GT(decided.counters.pairs_tested, 100u);
  EXPECT_TRUE(decided.frames == run_replay(shapes_only, config(kReferenceBroad, "obb-tree")).frames);
}

// Polytopes among analytic capsules and spheres, through the pipeline: each polytope-capsule and
// polytope-sphere candidate decided as the capsule against the polytope's triangles decides, pair by
// pair, away from rounding at the surface rule's boundaries.
TEST(Convex, PolytopesAmongCapsulesAndSpheresFollowTheTrianglesRule) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::polytope_crowd(seed, 240);
  scene.mesh_specs[2] = {
      {"generator", "capsule"}, {"triangles", 48}, {"radius", 0.4}, {"half_length", 0.5}, {"shape", "capsule"}};
  scene.mesh_specs[3] = sphere_spec(60, 1.0, true);
  for (std::size_t m : {2u, 3u}) scene.meshes[m] = mesh_from_spec(scene.mesh_specs[m], "test", "");
  const Replay replay = record(scene);
  const SceneGeometry& g = replay.geometry;
  const RunResult got = run_replay(replay, config(kReferenceBroad, "shapes"));
  auto broad = find_broad(kReferenceBroad).make({});
  broad->prepare(g);
  using Kind = AnalyticShape::Kind;
  std::size_t compared = 0, met = 0;
  std::vector<Pair> candidates;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    broad->find_pairs(replay.frame(f), candidates);
    for (const Pair& pair : candidates) {
      uint32_t i = pair.i, j = pair.j;
      if (g.shape_of_mesh(g.object_mesh[i]).kind != Kind::Convex) std::swap(i, j);
      const AnalyticShape p = g.shape_of_mesh(g.object_mesh[i]), o = g.shape_of_mesh(g.object_mesh[j]);
      if (p.kind != Kind::Convex || (o.kind != Kind::Capsule && o.kind != Kind::Sphere)) continue;
      const WorldCapsule c = capsule_in_model_frame(world_capsule(o, replay.frame(f)[j]), replay.frame(f)[i]);
      double nearest = 1e300, farthest = 0;
      for (const Triangle<double>& t : p.polytope->triangles)
        nearest = std::min(nearest, segment_triangle_distance2(c.a, c.b, t));
      for (const Vec3<double>& v : p.polytope->vertices)
        farthest = std::max(farthest, point_segment_distance2(v, c.a, c.b));
      if (std::min(std::fabs(std::sqrt(nearest) - c.radius), std::fabs(std::sqrt(farthest) - c.radius)) < 1e-9)
        continue;
      uint64_t tested = 0;
      const bool expected = capsule_meets_mesh_double(c, p.polytope->triangles, tested);
      EXPECT_EQ(std::binary_search(got.frames[f].begin(), got.frames[f].end(), pair), expected)
          << "frame " << f << " pair " << pair.i << "," << pair.j;
      ++compared;
      met += expected;
    }
  }
  EXPECT_GT(compared, 100u);
  EXPECT_GT(met, 20u);
}

TEST(Convex, ModelAutoTakesASmallConvexMeshAsItsPolytope) {
  SceneGeometry geometry;
  geometry.meshes = {make_polytope(40, 1.0, 2), make_cube(0.5), make_torus(200, 1.0, 0.3), make_uv_sphere(1000, 1.0),
                     make_blob(100, 1.0, 0.4, 2)};
  geometry.object_mesh = {0, 1, 2, 3, 4};
  const std::vector<std::string> said = model_shapes(geometry, parse_model("auto"));
  ASSERT_EQ(said.size(), 2u);
  EXPECT_NE(said[0].find("model: mesh 0 (40 triangles) as the convex polytope of 22 vertices and 40 faces"),
            std::string::npos)
      << said[0];
  EXPECT_EQ(geometry.shape_of_mesh(0).kind, AnalyticShape::Kind::Convex);
  EXPECT_EQ(geometry.shape_of_mesh(1).kind, AnalyticShape::Kind::Box) << "a box stays the simpler shape";
  for (std::size_t m : {2u, 3u, 4u}) EXPECT_EQ(geometry.shape_of_mesh(m).kind, AnalyticShape::Kind::Mesh) << m;
}

TEST(Convex, SceneJsonReadsGivenPolytopesAndNamesBadInput) {
  // A cube of side 2 given by its corners and six quadrilaterals.
  const nlohmann::json cube = {
      {"generator", "polytope"},
      {"vertices",
       {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {1, 1, 1}, {-1, 1, 1}}},
      {"faces", {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}}},
      {"shape", "convex"}};
  const nlohmann::json doc = {{"meshes", {cube}}, {"objects", {{{"mesh", 0}}}}};
  const SceneGeometry g = parse_scene_json(doc, "test", "", mesh_from_spec).geometry();
  ASSERT_EQ(g.shapes.size(), 1u);
  ASSERT_EQ(g.shapes[0].kind, AnalyticShape::Kind::Convex);
  ASSERT_TRUE(g.shapes[0].polytope);
  EXPECT_EQ(g.shapes[0].polytope->normals.size(), 6u);
  EXPECT_EQ(g.meshes[0].size(), 12u);
  test::expect_scene_mesh_error({{"generator", "torus"}, {"shape", "convex"}},
                                "\"convex\", but the mesh is not a convex polytope");
  nlohmann::json bad = cube;
  bad["vertices"][6] = {0.5, 0.5, 0.5};  // a corner pushed in
  test::expect_scene_mesh_error(bad, "outer side of a face's plane");
  bad = cube;
  bad["faces"][1] = {4, 5, 6, 8};
  test::expect_scene_mesh_error(bad, "faces[1]: 8 is no vertex index (0 to 7)");
  bad = cube;
  bad.erase("faces");
  test::expect_scene_mesh_error(bad, "needs \"faces\"");
  bad = cube;
  bad["faces"].erase(5);
  test::expect_scene_mesh_error(bad, "an edge of 1 triangles");
}

}  // namespace
}  // namespace collide
