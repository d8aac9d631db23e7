// Simulation: motion, the elastic response, determinism of the seeded generator, the earlier CUDA port's
// correctness scenes, and the round trip of a simulated run through V-Collide files.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>
#include <random>
#include <set>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/motion.hpp"
#include "collide/random.hpp"
#include "generators/scenes.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

std::vector<std::size_t> frames_with_contact(const RunResult& run) {
  std::vector<std::size_t> frames;
  for (std::size_t f = 0; f < run.frames.size(); ++f)
    if (!run.frames[f].empty()) frames.push_back(f);
  return frames;
}

TEST(Random, CounterBasedNumbersArePureAndWellSpread) {
  EXPECT_EQ(random_bits(7, 3, 11), random_bits(7, 3, 11));
  EXPECT_NE(random_bits(7, 3, 11), random_bits(8, 3, 11));
  EXPECT_NE(random_bits(7, 3, 11), random_bits(7, 4, 11));
  double sum = 0, sum2 = 0, lo = 1, hi = 0;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const double u = uniform(42, 0, k);
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    const double z = normal(42, 1, 2 * k);
    sum += z;
    sum2 += z * z;
  }
  EXPECT_GT(lo, 0.0);
  EXPECT_LE(hi, 1.0);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.02);
}

TEST(Response, HeadOnEqualMassesExchangeVelocities) {
  std::vector<ObjectState> objects(2);
  objects[0].velocity = {1, 0.5, 0};
  objects[1].velocity = {-2, 0, 0.25};
  apply_elastic_response(objects, {{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  // Components along x are exchanged, the others kept.
  EXPECT_TRUE(objects[0].velocity == (Vec3<double>{-2, 0.5, 0}));
  EXPECT_TRUE(objects[1].velocity == (Vec3<double>{1, 0, 0.25}));
}

TEST(Response, SeparatingPairsAreLeftAlone) {
  std::vector<ObjectState> objects(2);
  objects[0].velocity = {-1, 0, 0};
  objects[1].velocity = {1, 0, 0};
  apply_elastic_response(objects, {{0, 0, 0}, {1, 0, 0}}, {{0, 1}});
  EXPECT_TRUE(objects[0].velocity == (Vec3<double>{-1, 0, 0}));
  EXPECT_TRUE(objects[1].velocity == (Vec3<double>{1, 0, 0}));
}

TEST(Response, ResultDoesNotDependOnPairOrder) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const std::size_t n = 40;
  std::vector<ObjectState> objects(n);
  std::vector<Vec3<double>> centroids(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      objects[i].velocity[k] = normal(seed, i, 2 * k);
      centroids[i][k] = uniform(seed, i, 10 + k);
    }
  std::vector<Pair> pairs;
  for (uint32_t i = 0; i < n; ++i)
    for (uint32_t j = i + 1; j < n; ++j)
      if (random_bits(seed, i, 100 + j) % 4 == 0) pairs.push_back({i, j});
  auto first = objects;
  apply_elastic_response(first, centroids, pairs);
  std::mt19937_64 shuffle(seed);
  for (int round = 0; round < 5; ++round) {
    std::shuffle(pairs.begin(), pairs.end(), shuffle);
    auto again = objects;
    apply_elastic_response(again, centroids, pairs);
    for (std::size_t i = 0; i < n; ++i) ASSERT_TRUE(again[i].velocity == first[i].velocity) << "object " << i;
  }
  // Momentum is conserved, up to rounding.
  Vec3<double> before{0, 0, 0}, after{0, 0, 0};
  for (std::size_t i = 0; i < n; ++i) {
    before = before + objects[i].velocity;
    after = after + first[i].velocity;
  }
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(before[k], after[k], 1e-9);
}

TEST(Motion, BrownianRunsAreReproducibleAndSeeded) {
  BrownianOptions o;
  o.objects = 50;
  o.frames = 10;
  const Replay a = test::record(make_brownian(o)), b = test::record(make_brownian(o));
  o.seed = 2;
  const Replay c = test::record(make_brownian(o));
  ASSERT_EQ(a.poses.size(), b.poses.size());
  bool differs = false;
  for (std::size_t k = 0; k < a.poses.size(); ++k) {
    ASSERT_TRUE(a.poses[k].affine.translation == b.poses[k].affine.translation);
    differs = differs || !(a.poses[k].affine.translation == c.poses[k].affine.translation);
  }
  EXPECT_TRUE(differs);
  // Walls keep every object origin inside the world cube.
  const SceneDescription scene = make_brownian(o);
  for (const Pose& p : c.poses)
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p.affine.translation[k], scene.walls->lo[k]);
      EXPECT_LE(p.affine.translation[k], scene.walls->hi[k]);
    }
}

TEST(Motion, LinearMotionAndSpin) {
  SceneDescription scene = make_two_spheres(24, 3, ResponseModel::None);
  scene.objects[0].angular_velocity = {0, 0, 1.5707963267948966};  // a quarter turn a frame
  const Replay replay = test::record(scene);
  EXPECT_NEAR(replay.frame(2)[0].affine.translation.y, -5.55 + 0.2, 1e-12);
  // After two quarter turns about z the x axis points along -x.
  EXPECT_NEAR(replay.frame(2)[0].affine.linear(0, 0), -1.0, 1e-12);
}

// The spin step is written out for host and device alike: it must be Eigen's rotation.
TEST(Motion, SpinIsEigensAngleAxis) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (uint64_t k = 0; k < 200; ++k) {
    const Vec3<double> w{normal(seed, k, 0), normal(seed, k, 2), normal(seed, k, 4)};
    const double dt = 2 * uniform(seed, k, 6);
    const Mat3<double> ours = spin_rotation(w, dt);
    const Eigen::Vector3d axis(w.x, w.y, w.z);
    const Eigen::Matrix3d eigen = Eigen::AngleAxisd(axis.norm() * dt, axis.normalized()).toRotationMatrix();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(ours(r, c), eigen(r, c), 4e-16) << "row " << r << " column " << c;
  }
}

// From 4,096 objects the host steps the motion on every core: the same states as one core's loop.
TEST(Motion, EveryCoreStepsAsOneWould) {
  BrownianOptions o;
  o.objects = 6000;
  o.frames = 4;
  const SceneDescription scene = make_brownian(o);
  const Replay recorded = record_motion(scene);
  std::vector<ObjectState> objects = scene.objects;
  const MotionStep step = scene.motion_step();
  std::size_t differing = 0;
  for (std::size_t f = 0; f < scene.frames; ++f) {
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const Pose p = pose_of(objects[i]);
      const Pose& q = recorded.frame(f)[i];
      differing += !(p.affine.translation == q.affine.translation) ||
                   !(p.affine.linear.row[0] == q.affine.linear.row[0]) ||
                   !(p.affine.linear.row[1] == q.affine.linear.row[1]) ||
                   !(p.affine.linear.row[2] == q.affine.linear.row[2]);
    }
    for (std::size_t i = 0; i < objects.size(); ++i) advance_object(step, objects[i], i, f);
  }
  EXPECT_EQ(differing, 0u);
}

// Without GPU phases that chain there is nowhere on the device to put the poses: one clear error.
TEST(Motion, DeviceMotionNeedsGpuPhasesThatChain) {
  const SceneDescription scene = make_two_spheres(24, 3, ResponseModel::Elastic);
  SimulationOptions options;
  options.motion = MotionDevice::Device;
  EXPECT_THROW(simulate(scene, test::config("linked-list", "obb-tree"), options), UnsupportedError);
}

TEST(SeedScenes, TwoSpheresMeetOnceInTheMiddleWithResponse) {
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies()) {
      if (!test::runs_here(b) || !test::runs_here(n)) continue;
      const SimulationResult sim = simulate(make_two_spheres(), test::config(b.name, n.name));
      EXPECT_EQ(frames_with_contact(sim.run), (std::vector<std::size_t>{46})) << b.name << " x " << n.name;
      EXPECT_EQ(sim.run.frames[46], (std::vector<Pair>{{0, 1}}));
    }
}

TEST(SeedScenes, TwoSpheresPassThroughWithoutResponse) {
  // Centres 11.1 - 0.2 f apart: the surfaces meet while that is at most 2, frames 46 to 65.
  const SimulationResult sim = simulate(make_two_spheres(200, 100, ResponseModel::None), PipelineConfig{});
  std::vector<std::size_t> expected;
  for (std::size_t f = 46; f <= 65; ++f) expected.push_back(f);
  EXPECT_EQ(frames_with_contact(sim.run), expected);
}

TEST(SeedScenes, SpherePairsEachMeetOnceAndOnlyTheirPartner) {
  const SimulationResult sim = simulate(make_sphere_pairs(), PipelineConfig{});
  ASSERT_EQ(sim.replay.geometry.object_count(), 1024u);
  std::vector<int> contacts(512, 0);
  std::set<std::size_t> distinct_frames;
  for (std::size_t f = 0; f < sim.run.frames.size(); ++f)
    for (const Pair& p : sim.run.frames[f]) {
      ASSERT_EQ(p.i / 2, p.j / 2) << "spheres of different pairs met in frame " << f;
      ++contacts[p.i / 2];
      distinct_frames.insert(f);
    }
  for (int c : contacts) EXPECT_EQ(c, 1);
  EXPECT_GT(distinct_frames.size(), 5u);  // pairs meet at different times
}

TEST(SeedScenes, BrownianSizesOfTheSeed) {
  for (std::size_t t : {8u, 24u}) {
    BrownianOptions o;
    o.triangles = t;
    o.frames = 1;
    const SceneDescription s = make_brownian(o);
    EXPECT_EQ(s.meshes[0].size(), t);
    EXPECT_EQ(s.objects.size(), 1024u);
  }
}

TEST(Replay, SimulatedRunWrittenAsVCollideFilesReplaysTheSamePairs) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 80, 6, 1.5);
  scene.response = ResponseModel::Elastic;
  const SimulationResult sim = simulate(scene, PipelineConfig{});
  const auto dir = std::filesystem::temp_directory_path() / ("collide-replay-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  write_vcollide_meshes((dir / "m.inp").string(), vcollide_blocks(sim.replay.geometry));
  write_vcollide_poses((dir / "t").string(), sim.replay.poses, scene.objects.size());
  const Replay back = load_vcollide((dir / "m.inp").string(), (dir / "t").string(), scene.objects.size());
  std::filesystem::remove_all(dir);
  const RunResult replayed = run_replay(back, PipelineConfig{});
  EXPECT_EQ(replayed.frames, sim.run.frames);
  const std::size_t pairs = test::total_pairs(sim.run);
  EXPECT_GT(pairs, 0u);
}

}  // namespace
}  // namespace collide

namespace collide {
namespace {

TEST(Replay, RecordedMotionEqualsTheSimulatedPosesWithoutResponse) {
  BrownianOptions o;
  o.objects = 100;
  o.frames = 6;
  const SceneDescription scene = make_brownian(o);
  const Replay motion = record_motion(scene), simulated = simulate(scene, PipelineConfig{}).replay;
  ASSERT_EQ(motion.poses.size(), simulated.poses.size());
  for (std::size_t k = 0; k < motion.poses.size(); ++k) {
    ASSERT_TRUE(motion.poses[k].affine.translation == simulated.poses[k].affine.translation);
    for (int r = 0; r < 3; ++r)
      ASSERT_TRUE(motion.poses[k].affine.linear.row[r] == simulated.poses[k].affine.linear.row[r]);
  }
  SceneDescription bouncing = scene;
  bouncing.response = ResponseModel::Elastic;
  EXPECT_THROW(record_motion(bouncing), UnsupportedError);
}

// A run that keeps no poses (a million objects' are 112 MB a frame) finds the same pairs.
TEST(Replay, SimulationWithoutRecordingKeepsNoPosesAndTheSamePairs) {
  const SceneDescription scene = make_sphere_pairs(16, 80, 40, 3, ResponseModel::Elastic);
  SimulationOptions quiet;
  quiet.record_poses = false;
  const SimulationResult recorded = simulate(scene, PipelineConfig{}),
                         unrecorded = simulate(scene, PipelineConfig{}, quiet);
  EXPECT_TRUE(unrecorded.replay.poses.empty());
  EXPECT_EQ(recorded.replay.poses.size(), scene.frames * scene.objects.size());
  EXPECT_EQ(recorded.run.frames, unrecorded.run.frames);
  const std::size_t pairs = test::total_pairs(recorded.run);
  EXPECT_GT(pairs, 0u);
}

}  // namespace
}  // namespace collide
