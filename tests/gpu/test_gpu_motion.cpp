// The motion integrated on the device (simulate --motion device) against the host's: bit for bit
// where both sides round alike (linear motion, walls, the elastic response), to rounding where
// the maths libraries may differ (Brownian steps, spin), and in every case the pairs the CPU finds
// on the device's own poses. Without a GPU every test reports skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "collide/error.hpp"
#include "generators/families.hpp"
#include "generators/scenes.hpp"
#include "pipeline/device_motion.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;

#define SKIP_WITHOUT_GPU()                                         \
  do {                                                             \
    std::string why;                                               \
    if (!device_available(Device::Gpu, &why)) GTEST_SKIP() << why; \
  } while (0)

SimulationOptions on_device() {
  SimulationOptions o;
  o.motion = MotionDevice::Device;
  return o;
}

// Crowded, walled, every pair's response applied: a scene where the order of the impulses matters.
SceneDescription walled_scene(uint64_t seed, ResponseModel response, bool spin) {
  SceneDescription scene = test::random_scene(seed, 300, 24, 3.0);
  scene.response = response;
  Aabb walls{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (const ObjectState& o : scene.objects)
    for (int k = 0; k < 3; ++k) {
      walls.lo[k] = std::min(walls.lo[k], o.position[k]);
      walls.hi[k] = std::max(walls.hi[k], o.position[k]);
    }
  scene.walls = walls;
  for (ObjectState& o : scene.objects) {
    o.velocity = 4.0 * o.velocity;  // some reach the walls within the run
    if (!spin) o.angular_velocity = {0, 0, 0};
  }
  return scene;
}

void expect_same_pairs(const RunResult& truth, const RunResult& got) {
  ASSERT_EQ(truth.frames.size(), got.frames.size());
  for (std::size_t f = 0; f < truth.frames.size(); ++f) EXPECT_EQ(truth.frames[f], got.frames[f]) << "frame " << f;
}

// The CPU pipeline's pairs on a run's recorded poses.
RunResult cpu_pairs_on(const Replay& replay) { return run_replay(replay, config("linked-list", "obb-tree")); }

// The scene simulated with its motion on the host and on the device: the same poses, bit for bit,
// and the same pairs; `device` gets the device's run.
void expect_motions_agree(const SceneDescription& scene, const PipelineConfig& gpu, SimulationResult& device) {
  const SimulationResult host = simulate(scene, gpu);
  device = simulate(scene, gpu, on_device());
  ASSERT_EQ(host.replay.poses.size(), device.replay.poses.size());
  std::size_t differing = 0;
  for (std::size_t k = 0; k < host.replay.poses.size(); ++k)
    differing += !(host.replay.poses[k].affine.translation == device.replay.poses[k].affine.translation);
  EXPECT_EQ(differing, 0u) << "poses that differ between the host's motion and the device's";
  expect_same_pairs(host.run, device.run);
}

TEST(GpuMotion, LinearMotionWallsAndResponseEqualTheHostsBitForBit) {
  SKIP_WITHOUT_GPU();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const SceneDescription scene = walled_scene(seed, ResponseModel::Elastic, /*spin=*/false);
  for (const std::string narrow : {"gpu-dfs", "gpu-all-triangles"}) {
    SCOPED_TRACE(narrow);
    const PipelineConfig gpu = config("gpu-cell-sweep", narrow);
    SimulationResult device;
    expect_motions_agree(scene, gpu, device);
    if (::testing::Test::HasFatalFailure()) return;
    const std::size_t pairs = test::total_pairs(device.run);
    EXPECT_GT(pairs, 0u) << "a scene without contact tests no response";
    for (const FrameStats& s : device.run.stats) EXPECT_TRUE(s.phases_chained);
  }
}

// walled_scene's spinning objects, each also taking Brownian steps.
SceneDescription brownian_spinning_scene(uint64_t seed, ResponseModel response) {
  SceneDescription scene = walled_scene(seed, response, /*spin=*/true);
  scene.motion = MotionModel::Brownian;
  scene.brownian_sigma = 0.05;
  return scene;
}

TEST(GpuMotion, BrownianSpinningRunFollowsTheHostToRounding) {
  SKIP_WITHOUT_GPU();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const SceneDescription scene = brownian_spinning_scene(seed, ResponseModel::None);
  const PipelineConfig gpu = config("gpu-radix", "gpu-warp");
  const SimulationResult host = simulate(scene, gpu);
  const SimulationResult device = simulate(scene, gpu, on_device());
  ASSERT_EQ(host.replay.poses.size(), device.replay.poses.size());
  double worst = 0;
  for (std::size_t k = 0; k < host.replay.poses.size(); ++k) {
    const Affine<double>& a = host.replay.poses[k].affine;
    const Affine<double>& b = device.replay.poses[k].affine;
    for (int r = 0; r < 3; ++r) {
      worst = std::max(worst, std::fabs(a.translation[r] - b.translation[r]));
      for (int c = 0; c < 3; ++c) worst = std::max(worst, std::fabs(a.linear(r, c) - b.linear(r, c)));
    }
  }
  // Positions of order 10, 24 frames of steps each within an ulp or two: far below 1e-9.
  EXPECT_LT(worst, 1e-9);
  // Whatever the last bits, the device's run finds on its own poses what the CPU finds on them.
  expect_same_pairs(cpu_pairs_on(device.replay), device.run);
}

TEST(GpuMotion, EveryChainingPairOfPhasesDecidesTheDevicesPosesAsTheCpuDoes) {
  SKIP_WITHOUT_GPU();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = brownian_spinning_scene(seed, ResponseModel::Elastic);
  scene.frames = test::test_frames(8);
  RunResult truth;
  bool have_truth = false;
  for (const auto& broad : broad_strategies()) {
    if (broad.device != Device::Gpu) continue;
    for (const std::string narrow : {"gpu-dfs", "gpu-warp", "gpu-all-triangles"}) {
      SCOPED_TRACE(broad.name + " + " + narrow);
      const SimulationResult device = simulate(scene, config(broad.name, narrow), on_device());
      const RunResult cpu = cpu_pairs_on(device.replay);
      expect_same_pairs(cpu, device.run);
      // The device's trajectory does not depend on the strategies that found the pairs.
      if (!have_truth) {
        truth = device.run;
        have_truth = true;
      } else {
        expect_same_pairs(truth, device.run);
      }
    }
  }
}

// Gravity, fixed objects (the pile's floor, and walled_scene's objects marked fixed with their
// velocities kept) and the reflection off them round alike on both sides: the same poses bit for bit.
TEST(GpuMotion, GravityAndFixedObjectsEqualTheHostsBitForBit) {
  SKIP_WITHOUT_GPU();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  PileOptions pile;
  pile.objects = 200;
  pile.frames = test::test_frames(30);
  pile.gravity = 0.002;
  SceneDescription walled = walled_scene(seed, ResponseModel::Elastic, /*spin=*/false);
  walled.gravity = {0, -0.01, 0.002};
  for (std::size_t i = 0; i < walled.objects.size(); i += 7) walled.objects[i].fixed = true;
  for (const SceneDescription& scene : {make_pile(pile), walled}) {
    const PipelineConfig gpu = config("gpu-cell-sweep", "gpu-dfs");
    SimulationResult device;
    expect_motions_agree(scene, gpu, device);
    if (::testing::Test::HasFatalFailure()) return;
    const std::size_t n = scene.objects.size();
    for (std::size_t i = 0; i < n; ++i) {
      if (!scene.objects[i].fixed) continue;
      for (std::size_t f = 1; f < device.replay.frame_count(); ++f) {
        ASSERT_TRUE(device.replay.frame(f)[i].affine.translation == device.replay.frame(0)[i].affine.translation)
            << "fixed object " << i << " moved in frame " << f;
      }
    }
  }
}

TEST(GpuMotion, WithoutRecordingNoPoseComesBack) {
  SKIP_WITHOUT_GPU();
  SceneDescription scene = walled_scene(7, ResponseModel::None, /*spin=*/true);
  SimulationOptions options = on_device();
  options.record_poses = false;
  const SimulationResult quiet = simulate(scene, config("gpu-cell-sweep", "gpu-dfs"), options);
  const SimulationResult recorded = simulate(scene, config("gpu-cell-sweep", "gpu-dfs"), on_device());
  EXPECT_TRUE(quiet.replay.poses.empty());
  expect_same_pairs(recorded.run, quiet.run);
  // The frame's span on the device holds the step and the narrow phase's device work.
  for (std::size_t f = 1; f < quiet.run.stats.size(); ++f) {
    const FrameStats& stats = quiet.run.stats[f];
    EXPECT_GT(stats.motion_device_seconds, 0.0) << "frame " << f;
    ASSERT_TRUE(stats.narrow_profile) << "frame " << f;
    EXPECT_GE(stats.frame_device_seconds, stats.motion_device_seconds) << "frame " << f;
    EXPECT_GE(stats.frame_device_seconds, stats.narrow_profile->device_seconds) << "frame " << f;
  }
}

// The frame without its step (the bench's motion:resident): its span on the device starts at the
// broad phase's first work, inside the span that starts at the step; the profile read later, or
// twice, reads the same events.
TEST(GpuMotion, TheSpanWithoutTheStepLiesInsideTheFrames) {
  SKIP_WITHOUT_GPU();
  const SceneDescription scene = walled_scene(5, ResponseModel::None, /*spin=*/true);
  Pipeline pipeline(scene.geometry(), config("gpu-cell-sweep", "gpu-dfs"));
  DeviceMotion motion(scene);
  for (std::size_t frame = 0; frame < 6; ++frame) {
    if (frame > 0) {
      motion.advance(frame - 1);
      motion.wait();
    }
    FrameStats with_stats;
    pipeline.detect_resident(motion.poses(), &with_stats);
    FrameStats whole = pipeline.last_frame_stats(), detection = pipeline.last_frame_stats();
    ASSERT_TRUE(whole.broad_profile && whole.narrow_profile) << "frame " << frame;
    EXPECT_EQ(whole.narrow_profile->device_seconds, with_stats.narrow_profile->device_seconds) << "frame " << frame;
    EXPECT_EQ(whole.broad_profile->device_seconds, with_stats.broad_profile->device_seconds) << "frame " << frame;
    EXPECT_NE(whole.broad_profile->started, nullptr) << "frame " << frame;
    if (frame == 0) continue;  // frame 0's poses came with the constructor: no step to span from
    motion.time_frame(whole);
    motion.time_frame(detection, /*step_in_span=*/false);
    EXPECT_GT(detection.frame_device_seconds, 0.0) << "frame " << frame;
    EXPECT_GE(detection.frame_device_seconds, detection.narrow_profile->device_seconds) << "frame " << frame;
    EXPECT_LE(detection.frame_device_seconds, whole.frame_device_seconds) << "frame " << frame;
    EXPECT_EQ(detection.motion_device_seconds, whole.motion_device_seconds) << "frame " << frame;
  }
}

TEST(GpuMotion, PhasesThatDoNotChainAreRefused) {
  SKIP_WITHOUT_GPU();
  const SceneDescription scene = walled_scene(3, ResponseModel::None, /*spin=*/false);
  EXPECT_THROW(simulate(scene, config("gpu-cell-sweep", "gpu-bfs"), on_device()), UnsupportedError);
  EXPECT_THROW(simulate(scene, config("linked-list", "gpu-dfs"), on_device()), UnsupportedError);
  PipelineConfig unchained = config("gpu-cell-sweep", "gpu-dfs");
  unchained.options.chain_phases = false;
  EXPECT_THROW(simulate(scene, unchained, on_device()), UnsupportedError);
}

}  // namespace
}  // namespace collide
