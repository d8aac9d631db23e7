// narrow `shapes`: analytic boxes against boxes and spheres by the surface rule (solids overlap,
// neither strictly inside the other), at hand-made edges and against the boxes' own meshes (which
// are the boxes exactly); `--model auto` takes a mesh that tiles a box as that box.
#include <gtest/gtest.h>

#include <cmath>

#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/scene_description.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "pipeline/model.hpp"
#include "strategies/narrow/spheres/box_contact.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;

Mat3<double> about_z(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {{{c, -s, 0}, {s, c, 0}, {0, 0, 1}}};
}

AnalyticShape box_shape(double half) {
  AnalyticShape b;
  b.kind = AnalyticShape::Kind::Box;
  b.half = {half, half, half};
  return b;
}

WorldBox box_at(double half, Vec3<double> at, const Mat3<double>& rotation = Mat3<double>::identity()) {
  return world_box(box_shape(half), make_similarity_pose(rotation, 1.0, at));
}

TEST(Shapes, BoxesMeetWhereTheirSurfacesDo) {
  const WorldBox unit = box_at(1, {0, 0, 0});
  EXPECT_TRUE(boxes_meet_double(unit, box_at(1, {2, 0, 0}))) << "face on face";
  EXPECT_FALSE(boxes_meet_double(unit, box_at(1, {2.001, 0, 0})));
  EXPECT_TRUE(boxes_meet_double(unit, box_at(1, {1.5, 1.5, 0}))) << "overlapping corners";
  EXPECT_FALSE(boxes_meet_double(unit, box_at(0.5, {0, 0, 0}))) << "strictly inside: no surface contact";
  EXPECT_FALSE(boxes_meet_double(box_at(0.5, {0.2, 0, 0}), unit)) << "inside, either order";
  EXPECT_TRUE(boxes_meet_double(unit, box_at(0.5, {0.5, 0, 0}))) << "inside, touching the face from within";
  // Turned 45 degrees about z, a unit box reaches sqrt(2) along x.
  EXPECT_TRUE(boxes_meet_double(unit, box_at(1, {2.3, 0, 0}, about_z(M_PI / 4))));
  EXPECT_FALSE(boxes_meet_double(unit, box_at(1, {2.5, 0, 0}, about_z(M_PI / 4))));
  // Edge on edge, crossed: only an axis from two edges' cross product separates them.
  const WorldBox crossed = box_at(1, {2.0, 2.0, 0}, about_z(M_PI / 4));
  EXPECT_EQ(boxes_meet_double(unit, crossed), std::sqrt(2.0) + 1 >= 2 * std::sqrt(2.0));
}

TEST(Shapes, ASphereMeetsABoxWhereTheirSurfacesDo) {
  const WorldBox unit = box_at(1, {0, 0, 0});
  EXPECT_TRUE(sphere_meets_box_double({1.4, 0, 0}, 0.5, unit));
  EXPECT_FALSE(sphere_meets_box_double({1.6, 0, 0}, 0.5, unit));
  EXPECT_FALSE(sphere_meets_box_double({0, 0, 0}, 0.5, unit)) << "sphere strictly inside the box";
  EXPECT_TRUE(sphere_meets_box_double({0, 0, 0}, 1.0, unit)) << "inside, touching every face";
  EXPECT_FALSE(sphere_meets_box_double({0, 0, 0}, 2.0, unit)) << "box strictly inside the sphere";
  EXPECT_TRUE(sphere_meets_box_double({0, 0, 0}, 1.7, unit)) << "the sphere cuts the corners off";
  EXPECT_TRUE(sphere_meets_box_double({0, 0, 0}, std::sqrt(3.0), unit) ||
              sphere_meets_box_double({0, 0, 0}, std::nextafter(std::sqrt(3.0), 2.0), unit))
      << "through the corners";
  // Past a corner: nearer than the radius along the diagonal only where the corner is.
  EXPECT_TRUE(sphere_meets_box_double({1.5, 1.5, 1.5}, 0.9, unit));
  EXPECT_FALSE(sphere_meets_box_double({1.5, 1.5, 1.5}, 0.8, unit));
  // A box turned 45 degrees about z holds (1.3, 0, 0) 0.08 from its nearest face.
  const WorldBox turned = box_at(1, {0, 0, 0}, about_z(M_PI / 4));
  EXPECT_FALSE(sphere_meets_box_double({1.3, 0, 0}, 0.05, turned));
  EXPECT_TRUE(sphere_meets_box_double({1.3, 0, 0}, 0.1, turned));
}

// A Brownian crowd of analytic boxes of many sizes (small ones inside large ones too): `shapes`
// gives exactly what obb-tree gives on their meshes, which are the boxes, and decides every pair
// without a triangle test. In exact, the boxes go to obb-tree and the answer is the same.
TEST(Shapes, BoxesGiveTheirMeshesAnswers) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  BrownianOptions o;
  o.objects = 400;
  o.mesh_spec = nlohmann::json{{"generator", "cube"}, {"half_side", 0.5}, {"shape", "box"}};
  o.density = 0.3;
  o.frames = test::test_frames(4);
  o.seed = seed;
  SceneDescription scene = make_brownian(o);
  for (std::size_t i = 0; i < scene.objects.size(); ++i) scene.objects[i].scale *= 0.2 + 1.6 * uniform(5, i, 0);
  const Replay replay = record(scene);
  ASSERT_EQ(replay.geometry.shape_of_mesh(0).kind, AnalyticShape::Kind::Box);
  const RunResult meshes = run_replay(replay, config(kReferenceBroad, "obb-tree"));
  const RunResult boxes = run_replay(replay, config(kReferenceBroad, "shapes"));
  const std::size_t hits = test::total_pairs(meshes);
  ASSERT_GT(hits, 50u);
  EXPECT_EQ(boxes.frames, meshes.frames);
  EXPECT_EQ(boxes.counters.triangle_tests, 0u);
  EXPECT_GT(boxes.counters.pairs_tested, 0u);
  EXPECT_EQ(run_replay(replay, config(kReferenceBroad, "shapes", Precision::Exact)).frames,
            run_replay(replay, config(kReferenceBroad, "obb-tree", Precision::Exact)).frames);
  // `spheres` leaves boxes to obb-tree: the meshes' answer, with their triangle tests.
  const RunResult spheres = run_replay(replay, config(kReferenceBroad, "spheres"));
  EXPECT_EQ(spheres.frames, meshes.frames);
  EXPECT_GT(spheres.counters.triangle_tests, 0u);
}

// Spheres and boxes together: the box-box and sphere-box pairs follow box_contact.hpp's rules, the
// sphere pairs `spheres`' rule, pair by pair.
TEST(Shapes, SpheresAndBoxesTogetherFollowEachRule) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 150, test::test_frames(3), 2.0);
  scene.mesh_specs[0]["shape"] = "sphere";
  bool has_cube = false;
  for (auto& spec : scene.mesh_specs)
    if (spec.value("generator", "") == "cube") {
      spec["shape"] = "box";
      has_cube = true;
    }
  ASSERT_TRUE(has_cube) << "random_scene has no cube mesh any more";
  const Replay replay = record(scene);
  const RunResult got = run_replay(replay, config(kReferenceBroad, "shapes"));
  const RunResult sphere_only = run_replay(replay, config(kReferenceBroad, "spheres"));
  auto candidates = find_broad(kReferenceBroad).make(StrategyOptions{});
  candidates->prepare(replay.geometry);
  std::size_t box_pairs = 0, box_hits = 0, sphere_mesh_pairs = 0, sphere_mesh_hits = 0;
  std::vector<Pair> pairs;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    candidates->find_pairs(replay.frame(f), pairs);
    for (const Pair& p : pairs) {
      const AnalyticShape a = replay.geometry.shape_of_mesh(replay.geometry.object_mesh[p.i]);
      const AnalyticShape b = replay.geometry.shape_of_mesh(replay.geometry.object_mesh[p.j]);
      using Kind = AnalyticShape::Kind;
      const bool hit = std::binary_search(got.frames[f].begin(), got.frames[f].end(), p);
      const Pose& pa = replay.frame(f)[p.i];
      const Pose& pb = replay.frame(f)[p.j];
      if ((a.kind == Kind::Sphere) != (b.kind == Kind::Sphere) && (a.kind == Kind::Mesh || b.kind == Kind::Mesh)) {
        // A sphere and a mesh: the sphere, as a capsule of zero length, against every triangle.
        const bool a_sphere = a.kind == Kind::Sphere;
        const Pose& mesh_pose = a_sphere ? pb : pa;
        const WorldCapsule sphere = capsule_in_model_frame(world_capsule(a_sphere ? a : b, a_sphere ? pa : pb),
                                                           mesh_pose);
        bool expected = false;
        for (const Triangle<double>& t : replay.geometry.mesh_of(a_sphere ? p.j : p.i))
          expected = expected || capsule_meets_triangle_double(sphere, t);
        EXPECT_EQ(hit, expected) << "sphere and mesh, frame " << f << " pair " << p.i << "," << p.j;
        ++sphere_mesh_pairs;
        sphere_mesh_hits += expected;
        continue;
      }
      if (a.kind == Kind::Mesh || b.kind == Kind::Mesh || (a.kind == Kind::Sphere && b.kind == Kind::Sphere)) {
        // As `spheres` decides them: two spheres by their rule, a mesh by obb-tree.
        EXPECT_EQ(hit, std::binary_search(sphere_only.frames[f].begin(), sphere_only.frames[f].end(), p));
        continue;
      }
      ++box_pairs;
      bool expected;
      if (a.kind == Kind::Box && b.kind == Kind::Box) expected = boxes_meet_double(world_box(a, pa), world_box(b, pb));
      else if (a.kind == Kind::Box)
        expected = sphere_meets_box_double(pb.affine.apply(b.center), pb.scale * b.radius, world_box(a, pa));
      else expected = sphere_meets_box_double(pa.affine.apply(a.center), pa.scale * a.radius, world_box(b, pb));
      EXPECT_EQ(hit, expected) << "frame " << f << " pair " << p.i << "," << p.j;
      box_hits += expected;
    }
  }
  EXPECT_GT(box_pairs, 0u);
  EXPECT_GT(box_hits, 0u);
  EXPECT_GT(sphere_mesh_pairs, 0u);
  EXPECT_GT(sphere_mesh_hits, 0u);
}

// A sphere against a mesh is the sphere, not its tessellation: a plane between the tessellation's
// face and the sphere touches the sphere alone, in every mode `shapes` takes; a closed mesh around
// the sphere, clear of it, does not collide (no surface contact); beyond the radius nothing does.
TEST(Shapes, ASphereMeetsAMeshAsTheSphereNotItsTessellation) {
  const Mesh sphere_mesh = make_uv_sphere(24, 1.0);
  // The first triangle's plane: the tessellation lies wholly on its inner side, h from the centre.
  const Triangle<double>& face = sphere_mesh.front();
  Vec3<double> n = cross(face.v[1] - face.v[0], face.v[2] - face.v[0]);
  n = (1.0 / std::sqrt(dot(n, n))) * n;
  if (dot(n, face.v[0]) < 0) n = -1.0 * n;
  const double h = dot(n, face.v[0]);
  ASSERT_LT(h, 0.99);
  // A square of side 20 through the origin, normal n.
  Vec3<double> u = cross(n, std::fabs(n.x) < 0.9 ? Vec3<double>{1, 0, 0} : Vec3<double>{0, 1, 0});
  u = (10.0 / std::sqrt(dot(u, u))) * u;
  const Vec3<double> w = cross(n, u);
  const Mesh square = {{{u + w, -1.0 * u + w, -1.0 * u - w}}, {{u + w, -1.0 * u - w, u - w}}};
  AnalyticShape sphere;
  sphere.kind = AnalyticShape::Kind::Sphere;
  sphere.radius = 1.0;
  Replay replay;
  replay.geometry.meshes = {sphere_mesh, square, make_cube(5.0)};
  replay.geometry.shapes = {sphere, AnalyticShape{}, AnalyticShape{}};
  replay.geometry.object_mesh = {0, 1, 2};
  const Mat3<double> still = Mat3<double>::identity();
  const Vec3<double> away{100, 0, 0};  // the cube's place while the square is tried
  // Frame 0: the square between the face and the sphere; 1: inside the face; 2: past the radius;
  // 3: the cube around the sphere, the square away.
  for (const auto& [square_at, cube_at] : std::vector<std::pair<Vec3<double>, Vec3<double>>>{
           {0.5 * (h + 1) * n, away}, {(h - 0.01) * n, away}, {1.001 * n, away}, {away, {0, 0, 0}}}) {
    replay.poses.push_back(make_similarity_pose(still, 1.0, {0, 0, 0}));
    replay.poses.push_back(make_similarity_pose(still, 1.0, square_at));
    replay.poses.push_back(make_similarity_pose(still, 1.0, cube_at));
  }
  const std::vector<std::vector<Pair>> wanted = {{{0, 1}}, {{0, 1}}, {}, {}};
  for (Precision p : {Precision::Double, Precision::Filtered, Precision::Exact}) {
    EXPECT_EQ(run_replay(replay, config(kReferenceBroad, "shapes", p)).frames, wanted) << to_string(p);
  }
  // On the tessellation (obb-tree) the square between the face and the sphere is missed.
  const RunResult tessellated = run_replay(replay, config(kReferenceBroad, "obb-tree"));
  EXPECT_TRUE(tessellated.frames[0].empty());
  EXPECT_EQ(tessellated.frames[1], wanted[1]);
}

// In filtered and exact, a sphere against a box is decided in exact rationals as the sphere, not on
// its tessellation: the answers of double's own sphere and box test, away from touching.
TEST(Shapes, ASphereMeetsABoxAsTheSphereInEveryMode) {
  AnalyticShape sphere;
  sphere.kind = AnalyticShape::Kind::Sphere;
  sphere.radius = 1.0;
  Replay replay;
  replay.geometry.meshes = {make_uv_sphere(24, 1.0), make_cube(1.0)};
  replay.geometry.shapes = {sphere, box_shape(1.0)};
  replay.geometry.object_mesh = {0, 1};
  const Mat3<double> still = Mat3<double>::identity();
  // Along a diagonal, where the tessellation falls short of the sphere: the corner at (1, 1, 1).
  const Vec3<double> diagonal = (1.0 / std::sqrt(3.0)) * Vec3<double>{1, 1, 1};
  std::vector<std::vector<Pair>> wanted;
  for (double gap : {0.999, 0.99, 0.95, 1.01}) {
    const Vec3<double> centre = (std::sqrt(3.0) + gap) * diagonal;
    replay.poses.push_back(make_similarity_pose(still, 1.0, centre));
    replay.poses.push_back(make_similarity_pose(still, 1.0, {0, 0, 0}));
    const bool meets = sphere_meets_box_double(centre, 1.0, box_at(1.0, {0, 0, 0}));
    EXPECT_EQ(meets, gap < 1.0);
    wanted.push_back(meets ? std::vector<Pair>{{0, 1}} : std::vector<Pair>{});
  }
  for (Precision p : {Precision::Double, Precision::Filtered, Precision::Exact}) {
    EXPECT_EQ(run_replay(replay, config(kReferenceBroad, "shapes", p)).frames, wanted) << to_string(p);
  }
}

TEST(Shapes, ModelAutoTakesAMeshThatTilesABoxAsThatBox) {
  Mesh offset = make_cube(0.7);
  for (Triangle<double>& t : offset)
    for (auto& v : t.v) v = v + Vec3<double>{1, 2, 3};
  Mesh open = make_cube(0.7);
  open.pop_back();  // a face half covered: no closed box
  SceneGeometry geometry;
  geometry.meshes = {make_cube(0.7), offset, open, make_uv_sphere(1000, 1.0), make_torus(400, 1.0, 0.3)};
  geometry.object_mesh = {0, 1, 2, 3, 4};
  const std::vector<std::string> said = model_shapes(geometry, parse_model("auto"));
  ASSERT_EQ(said.size(), 2u);
  EXPECT_NE(said[0].find("model: mesh 0 (12 triangles) as the box of half extents (0.7, 0.7, 0.7)"), std::string::npos)
      << said[0];
  EXPECT_EQ(geometry.shape_of_mesh(0).kind, AnalyticShape::Kind::Box);
  EXPECT_EQ(geometry.shape_of_mesh(1).kind, AnalyticShape::Kind::Box);
  EXPECT_DOUBLE_EQ(geometry.shape_of_mesh(1).center.y, 2.0);
  EXPECT_DOUBLE_EQ(geometry.shape_of_mesh(1).half.z, 0.7);
  for (std::size_t m : {2u, 3u, 4u}) EXPECT_EQ(geometry.shape_of_mesh(m).kind, AnalyticShape::Kind::Mesh) << m;
  // A box turned in its own model frame is no axis-aligned box: left a mesh.
  Mesh turned = make_cube(0.7);
  for (Triangle<double>& t : turned)
    for (auto& v : t.v) v = about_z(0.3) * v;
  EXPECT_FALSE(box_of_mesh(turned).has_value());
}

TEST(Shapes, SceneJsonReadsTheBoxShape) {
  const nlohmann::json doc = {{"meshes", {{{"generator", "cube"}, {"half_side", 0.25}, {"shape", "box"}}}},
                              {"objects", {{{"mesh", 0}}}}};
  const SceneGeometry g = parse_scene_json(doc, "test", "", mesh_from_spec).geometry();
  ASSERT_EQ(g.shapes.size(), 1u);
  EXPECT_EQ(g.shapes[0].kind, AnalyticShape::Kind::Box);
  EXPECT_EQ(g.shapes[0].half.x, 0.25);
  nlohmann::json bad = doc;
  bad["meshes"][0]["generator"] = "sphere";
  try {
    parse_scene_json(bad, "bad.json", "", mesh_from_spec);
    ADD_FAILURE() << "a box on a sphere mesh was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cube generator"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace collide
