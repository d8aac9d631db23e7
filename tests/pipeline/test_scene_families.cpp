// The scene families (generators/families.hpp): each a pure function of its seed, with the objects,
// sizes, densities, terrain and gaps asked; fixed objects that neither the motion nor the response
// moves; gravity; and every family's scene file replaying it exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <set>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/motion.hpp"
#include "family_scenes.hpp"
#include "generators/families.hpp"
#include "generators/meshes.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using std::numbers::pi;

std::size_t fixed_count(const SceneDescription& scene) {
  return std::count_if(scene.objects.begin(), scene.objects.end(), [](const ObjectState& o) { return o.fixed; });
}

bool same_poses(const Replay& a, const Replay& b) {
  if (a.poses.size() != b.poses.size()) return false;
  for (std::size_t k = 0; k < a.poses.size(); ++k) {
    if (!(a.poses[k].affine.translation == b.poses[k].affine.translation)) return false;
    for (int r = 0; r < 3; ++r)
      if (!(a.poses[k].affine.linear.row[r] == b.poses[k].affine.linear.row[r])) return false;
  }
  return true;
}

// The bounding spheres' share of the walls' volume.
double volume_fraction(const SceneDescription& scene) {
  double volume = 0;
  for (const ObjectState& o : scene.objects) {
    if (o.fixed) continue;
    const double r = o.scale * bounding_sphere(scene.meshes[o.mesh]).radius;
    volume += 4.0 / 3.0 * pi * r * r * r;
  }
  const Vec3<double> size = scene.walls->hi - scene.walls->lo;
  return volume / (size.x * size.y * size.z);
}

TEST(Families, EachIsAPureFunctionOfItsSeed) {
  for (uint64_t seed : {1u, 7u}) {
    const auto a = test::family_scenes(seed, 3), b = test::family_scenes(seed, 3), c = test::family_scenes(seed + 1, 3);
    ASSERT_EQ(a.size(), c.size());
    for (std::size_t k = 0; k < a.size(); ++k) {
      SCOPED_TRACE(a[k].first);
      EXPECT_EQ(scene_to_json(a[k].second), scene_to_json(b[k].second));
      EXPECT_NE(scene_to_json(a[k].second), scene_to_json(c[k].second));
      EXPECT_TRUE(same_poses(test::record(a[k].second), test::record(b[k].second)));
    }
  }
}

TEST(Families, ObjectCountsAreAsAsked) {
  for (std::size_t n : {1u, 37u, 500u}) {
    MixedSizesOptions mixed;
    mixed.objects = n;
    EXPECT_EQ(make_mixed_sizes(mixed).objects.size(), n);
    GroundOptions ground;
    ground.objects = n;
    ground.terrain_triangles = 2000;
    const SceneDescription g = make_ground(ground);
    EXPECT_EQ(g.objects.size(), n + 1);  // and the terrain
    EXPECT_EQ(fixed_count(g), 1u);
    EXPECT_TRUE(g.objects.back().fixed);
    PileOptions pile;
    pile.objects = n;
    const SceneDescription p = make_pile(pile);
    EXPECT_EQ(p.objects.size() - fixed_count(p), n);  // and a floor tile under each column
    for (std::size_t i = 0; i < n; ++i) EXPECT_FALSE(p.objects[i].fixed);
    ClustersOptions clusters;
    clusters.objects = n;
    clusters.clusters = std::min<std::size_t>(n, 5);
    EXPECT_EQ(make_clusters(clusters).objects.size(), n);
  }
  for (std::size_t n : {1u, 2u, 5u}) {
    BigMeshesOptions big;
    big.objects = n;
    big.triangles = 400;
    EXPECT_EQ(make_big_meshes(big).objects.size(), n);
  }
}

TEST(Families, BadOptionsFailWithOneClearLine) {
  auto expect_input_error = [](auto&& make, const std::string& fragment) {
    try {
      make();
      ADD_FAILURE() << "no error; expected one naming " << fragment;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(fragment), std::string::npos) << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    }
  };
  MixedSizesOptions mixed;
  mixed.min_size = 20;
  expect_input_error([&] { make_mixed_sizes(mixed); }, "--min-size");
  GroundOptions ground;
  ground.resting = 1.5;
  expect_input_error([&] { make_ground(ground); }, "--resting");
  PileOptions pile;
  pile.gravity = -1;
  expect_input_error([&] { make_pile(pile); }, "--gravity");
  ClustersOptions clusters;
  clusters.clusters = 0;
  expect_input_error([&] { make_clusters(clusters); }, "--clusters");
  clusters.clusters = 4;
  clusters.density = 0.5;
  expect_input_error([&] { make_clusters(clusters); }, "--cluster-density");
  BigMeshesOptions big;
  big.gap = 0;
  expect_input_error([&] { make_big_meshes(big); }, "--gap");
}

TEST(MixedSizes, SizesSpanTheirRangeLogUniformlyAtTheDensity) {
  for (auto [lo, hi] : {std::pair{0.1, 10.0}, std::pair{0.5, 200.0}}) {
    MixedSizesOptions o;
    o.objects = 3000;
    o.min_size = lo;
    o.max_size = hi;
    o.density = 0.08;
    const SceneDescription scene = make_mixed_sizes(o);
    const double span = std::log(hi / lo);
    std::vector<double> logs;
    std::set<uint32_t> shapes;
    for (const ObjectState& s : scene.objects) {
      const double size = s.scale * bounding_sphere(scene.meshes[s.mesh]).radius;
      ASSERT_GE(size, lo * (1 - 1e-12));
      ASSERT_LE(size, hi * (1 + 1e-12));
      logs.push_back(std::log(size / lo) / span);  // 0 to 1 when log-uniform
      shapes.insert(s.mesh);
    }
    std::sort(logs.begin(), logs.end());
    EXPECT_LT(logs.front(), 0.01);
    EXPECT_GT(logs.back(), 0.99);
    for (double q : {0.25, 0.5, 0.75}) EXPECT_NEAR(logs[std::size_t(q * double(logs.size()))], q, 0.04);
    EXPECT_EQ(shapes.size(), 3u) << "spheres, cubes and tori";
    EXPECT_NEAR(volume_fraction(scene), o.density, 1e-9 * o.density);
    EXPECT_EQ(scene.motion, MotionModel::Brownian);
  }
}

// --resting-fixed: the resting objects are the scene's fixed ones, and only they (and the terrain).
TEST(Ground, RestingFixedFixesTheRestingObjectsOnly) {
  GroundOptions o;
  o.objects = 50;
  o.terrain_triangles = 2000;
  o.resting = 0.6;
  o.gap = 0;
  o.resting_fixed = true;
  o.frames = 3;
  const SceneDescription scene = make_ground(o);
  ASSERT_EQ(scene.objects.size(), 51u);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_EQ(scene.objects[i].fixed, i < 30) << "object " << i;
  EXPECT_TRUE(scene.objects.back().fixed);  // the terrain
  o.resting_fixed = false;
  const SceneDescription moving = make_ground(o);
  for (std::size_t i = 0; i < 50; ++i) EXPECT_FALSE(moving.objects[i].fixed) << "object " << i;
}

TEST(Ground, TheTerrainHasTheTrianglesAskedAndSpansTheWorld) {
  for (std::size_t t : {10000u, 20000u, 180000u}) {
    GroundOptions o;
    o.objects = 50;
    o.terrain_triangles = t;
    const SceneDescription scene = make_ground(o);
    const Mesh& terrain = scene.meshes[scene.objects.back().mesh];
    EXPECT_EQ(terrain.size(), t);
    const double side = scene.walls->hi.x;
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (const auto& tri : terrain)
      for (const auto& v : tri.v)
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], v[k]);
          hi[k] = std::max(hi[k], v[k]);
        }
    EXPECT_EQ(lo[0], 0.0);
    EXPECT_EQ(lo[2], 0.0);
    EXPECT_DOUBLE_EQ(hi[0], side);
    EXPECT_DOUBLE_EQ(hi[2], side);
    EXPECT_EQ(lo[1], 0.0);
    EXPECT_DOUBLE_EQ(hi[1], o.relief * side);  // the bumps scaled to the relief
    EXPECT_NEAR(volume_fraction(scene), o.density, 1e-9);
  }
  // A count that no grid of cells meets exactly comes within a row of cells.
  const HeightField odd = make_height_field(10001, 50, 50, 5, 8, 3);
  EXPECT_NEAR(double(2 * odd.nx * odd.nz), 10001, 2.0 * double(std::max(odd.nx, odd.nz)));
}

// The resting objects sit the gap above the terrain: apart from it, and touching it once lowered
// by twice the gap (the OBB tree and the reference agree on both).
TEST(Ground, RestingObjectsSitTheGapAboveTheTerrain) {
  for (double gap : {0.0, 0.01}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    GroundOptions o;
    o.objects = 40;
    o.resting = 0.5;
    o.gap = gap;
    o.terrain_triangles = 4000;
    o.frames = 1;
    const SceneDescription scene = make_ground(o);
    const uint32_t terrain = uint32_t(scene.objects.size() - 1);
    const std::size_t resting = 20;
    for (const char* narrow : {"obb-tree", kReferenceNarrow}) {
      const RunResult at_rest = run_replay(record_motion(scene), test::config("brute-force", narrow));
      std::set<uint32_t> touching;
      for (const Pair& p : at_rest.frames[0])
        if (p.j == terrain) touching.insert(p.i);
      SceneDescription lowered = scene;
      for (std::size_t i = 0; i < resting; ++i) lowered.objects[i].position.y -= 2 * gap + 1e-9;
      const RunResult low = run_replay(record_motion(lowered), test::config("brute-force", narrow));
      std::set<uint32_t> touching_low;
      for (const Pair& p : low.frames[0])
        if (p.j == terrain) touching_low.insert(p.i);
      for (uint32_t i = 0; i < resting; ++i) {
        EXPECT_EQ(touching.count(i), gap == 0 ? 1u : 0u) << narrow << ": resting object " << i;
        EXPECT_EQ(touching_low.count(i), 1u) << narrow << ": resting object " << i << " lowered";
      }
    }
  }
}

TEST(Clusters, DenseBallsInEmptySpace) {
  ClustersOptions o;
  o.objects = 600;
  o.clusters = 6;
  o.cluster_density = 0.25;
  o.density = 0.004;
  const SceneDescription scene = make_clusters(o);
  EXPECT_NEAR(volume_fraction(scene), o.density, 1e-9);
  // An equal share each, in order: each cluster's objects fill a ball of the local density.
  for (std::size_t c = 0; c < o.clusters; ++c) {
    Vec3<double> mean{0, 0, 0};
    const std::size_t n = 100;
    for (std::size_t i = c * n; i < (c + 1) * n; ++i) mean = mean + scene.objects[i].position;
    mean = (1.0 / double(n)) * mean;
    double reach = 0;
    for (std::size_t i = c * n; i < (c + 1) * n; ++i) {
      const Vec3<double> d = scene.objects[i].position - mean;
      reach = std::max(reach, std::sqrt(dot(d, d)));
    }
    const double ball = std::cbrt(double(n) / o.cluster_density);  // n unit spheres at the local density
    EXPECT_GT(reach, 0.7 * ball) << "cluster " << c;
    EXPECT_LT(reach, 1.3 * ball) << "cluster " << c;
  }
}

// A fixed object with every kind of motion set: none of it moves it, bit for bit; the others still move.
TEST(FixedObjects, NeitherTheMotionNorTheWallsMoveThem) {
  SceneDescription scene = test::random_scene(test::test_seed(), 6, 12);
  scene.motion = MotionModel::Brownian;
  scene.brownian_sigma = 0.3;
  scene.gravity = {0, -0.05, 0.01};
  scene.walls = Aabb{{0, 0, 0}, {2, 2, 2}};  // some origins start outside
  for (ObjectState& o : scene.objects) o.position = o.position + Vec3<double>{3, 0, 0};
  scene.objects[2].fixed = true;
  scene.objects[2].velocity = {1, -2, 3};
  scene.objects[2].angular_velocity = {0.5, 0, 0.25};
  const ObjectState start = scene.objects[2];
  std::vector<ObjectState> objects = scene.objects;
  const MotionStep step = scene.motion_step();
  for (std::size_t f = 0; f < 12; ++f) {
    for (std::size_t i = 0; i < objects.size(); ++i) advance_object(step, objects[i], i, f);
    EXPECT_TRUE(objects[2].position == start.position) << "frame " << f;
    EXPECT_TRUE(objects[2].velocity == start.velocity) << "frame " << f;
    for (int r = 0; r < 3; ++r) EXPECT_TRUE(objects[2].rotation.row[r] == start.rotation.row[r]) << "frame " << f;
  }
  EXPECT_FALSE(objects[3].position == scene.objects[3].position);
  const Replay replay = record_motion(scene);
  for (std::size_t f = 1; f < replay.frame_count(); ++f) {
    EXPECT_TRUE(replay.frame(f)[2].affine.translation == replay.frame(0)[2].affine.translation);
    for (int r = 0; r < 3; ++r)
      EXPECT_TRUE(replay.frame(f)[2].affine.linear.row[r] == replay.frame(0)[2].affine.linear.row[r]);
  }
}

// A moving object reflects off a fixed one (an infinite mass, whatever velocity its state holds),
// whichever of the pair it is; two fixed objects exchange nothing.
TEST(FixedObjects, TheResponseReflectsTheOtherOffThem) {
  for (bool fixed_first : {false, true}) {
    std::vector<ObjectState> objects(2);
    const uint32_t moving = fixed_first ? 1 : 0, fixed = 1 - moving;
    objects[fixed].fixed = true;
    objects[fixed].velocity = {5, 0, 0};  // ignored: a fixed object stands still
    objects[moving].velocity = {fixed_first ? -1.0 : 1.0, 0.5, 0};
    std::vector<Vec3<double>> centroids(2);
    centroids[fixed] = {fixed_first ? 0.0 : 1.0, 0, 0};
    centroids[moving] = {fixed_first ? 1.0 : 0.0, 0, 0};
    apply_elastic_response(objects, centroids, {{0, 1}});
    EXPECT_TRUE(objects[moving].velocity == (Vec3<double>{fixed_first ? 1.0 : -1.0, 0.5, 0})) << fixed_first;
    EXPECT_TRUE(objects[fixed].velocity == (Vec3<double>{5, 0, 0})) << fixed_first;
  }
  std::vector<ObjectState> both(2);
  both[0].fixed = both[1].fixed = true;
  both[0].velocity = {1, 0, 0};
  apply_elastic_response(both, {{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  EXPECT_TRUE(both[0].velocity == (Vec3<double>{1, 0, 0}));
  EXPECT_TRUE(both[1].velocity == (Vec3<double>{0, 0, 0}));
}

// Free fall, semi-implicit: the velocity takes each step's gravity before the position moves.
TEST(Gravity, ObjectsFallAndFixedOnesDoNot) {
  SceneDescription scene = make_two_spheres(24, 11, ResponseModel::None);
  scene.objects[0].velocity = {0, 0, 0};
  scene.objects[1].fixed = true;
  scene.gravity = {0, -0.25, 0};
  const Replay replay = record_motion(scene);
  // After f steps: v = -0.25 f, y = y0 - 0.25 f (f + 1) / 2.
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    EXPECT_NEAR(replay.frame(f)[0].affine.translation.y, -5.55 - 0.125 * double(f * (f + 1)), 1e-12) << "frame " << f;
    EXPECT_EQ(replay.frame(f)[1].affine.translation.y, 5.55);
  }
}

// Pressed by gravity onto its floor and each other, the pile's contacts hold frame after frame, and
// the floor stays where it is, bit for bit.
TEST(Pile, ManyContactsPersistFrameAfterFrame) {
  PileOptions o;
  o.objects = 125;
  o.frames = test::test_frames(40);
  const SceneDescription scene = make_pile(o);
  ASSERT_EQ(scene.response, ResponseModel::Elastic);
  const SimulationResult sim = simulate(scene, test::config("cell-sweep", "obb-tree"));
  for (std::size_t f = 0; f < sim.run.frames.size(); ++f) {
    const auto& pairs = sim.run.frames[f];
    EXPECT_GE(pairs.size(), 2 * o.objects) << "frame " << f;  // most objects touch several neighbours
    if (f == 0) continue;
    const auto& before = sim.run.frames[f - 1];
    std::vector<Pair> kept;
    std::set_intersection(pairs.begin(), pairs.end(), before.begin(), before.end(), std::back_inserter(kept));
    EXPECT_GE(double(kept.size()), 0.95 * double(before.size())) << "frame " << f;
  }
  for (std::size_t i = o.objects; i < scene.objects.size(); ++i)
    for (std::size_t f = 1; f < sim.replay.frame_count(); ++f)
      ASSERT_TRUE(sim.replay.frame(f)[i].affine.translation == sim.replay.frame(0)[i].affine.translation);
  // The pile moves: gravity and the response at work.
  EXPECT_FALSE(same_poses(sim.replay, record_motion([&] {
                            SceneDescription still = scene;
                            still.response = ResponseModel::None;
                            still.gravity = {0, 0, 0};
                            return still;
                          }())));
}

// Each pair starts the gap apart and closes to touch half way through: the reference sees some
// frames touch and some not, and the OBB tree the same.
TEST(BigMeshes, PairsStartTheGapApartAndTouchLater) {
  for (BigShape shape : {BigShape::Torus, BigShape::Blob, BigShape::Sphere}) {
    BigMeshesOptions o;
    o.triangles = 1500;
    o.shape = shape;
    o.frames = 9;
    o.gap = 0.02;
    const SceneDescription scene = make_big_meshes(o);
    SCOPED_TRACE(scene.mesh_specs[0].dump());
    const Replay replay = record_motion(scene);
    const RunResult reference = run_replay(replay, test::config("brute-force", kReferenceNarrow));
    const RunResult tree = run_replay(replay, test::config("cell-sweep", "obb-tree"));
    EXPECT_EQ(tree.frames, reference.frames);
    std::vector<bool> touching;
    for (const auto& f : reference.frames) touching.push_back(!f.empty());
    // Apart while closing the first gap (frames 0 to 3), touching after (5 to 8).
    for (std::size_t f = 0; f < 4; ++f) EXPECT_FALSE(touching[f]) << "frame " << f;
    for (std::size_t f = 5; f < 9; ++f) EXPECT_TRUE(touching[f]) << "frame " << f;
  }
}

// Each family's scene file reads back as the same scene: objects, meshes, motion, and the same
// recorded poses bit for bit.
TEST(Families, SceneFilesReplayThemExactly) {
  const auto dir = std::filesystem::temp_directory_path() / ("collide-families-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  for (const auto& [name, scene] : test::family_scenes(test::test_seed(), 4)) {
    SCOPED_TRACE(name);
    const std::string path = (dir / "scene.json").string();
    write_scene_json(path, scene);
    const SceneDescription back = read_scene_json(path, mesh_from_spec);
    EXPECT_EQ(scene_to_json(back), scene_to_json(scene));
    ASSERT_EQ(back.objects.size(), scene.objects.size());
    for (std::size_t i = 0; i < scene.objects.size(); ++i) {
      EXPECT_EQ(back.objects[i].fixed, scene.objects[i].fixed);
      EXPECT_EQ(back.objects[i].mesh, scene.objects[i].mesh);
      EXPECT_EQ(back.objects[i].scale, scene.objects[i].scale);
    }
    ASSERT_EQ(back.meshes.size(), scene.meshes.size());
    for (std::size_t m = 0; m < scene.meshes.size(); ++m) {
      ASSERT_EQ(back.meshes[m].size(), scene.meshes[m].size());
      for (std::size_t t = 0; t < scene.meshes[m].size(); ++t)
        for (int v = 0; v < 3; ++v) ASSERT_TRUE(back.meshes[m][t].v[v] == scene.meshes[m][t].v[v]);
    }
    EXPECT_TRUE(back.gravity == scene.gravity);
    EXPECT_TRUE(same_poses(test::record(back), test::record(scene)));
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace collide
