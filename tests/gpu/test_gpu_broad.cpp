// GPU broad phases against the CPU's brute force: the same candidates, canonical and once, frame
// after frame, under every policy (block size, sweep axis, a pair buffer that must grow), and the
// full pipeline with them equal to the reference. Without a GPU every test reports skipped.
#include <gtest/gtest.h>

#include <algorithm>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "family_scenes.hpp"
#include "generators/scenes.hpp"
#include "pipeline/pipeline.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::record;

std::vector<const BroadStrategy*> gpu_broad() {
  std::vector<const BroadStrategy*> out;
  for (const auto& s : broad_strategies())
    if (s.device == Device::Gpu) out.push_back(&s);
  return out;
}

#define SKIP_WITHOUT_GPU_STRATEGIES()                                         \
  do {                                                                        \
    std::string why;                                                          \
    if (gpu_broad().empty()) GTEST_SKIP() << "no GPU strategy in this build"; \
    if (!device_available(Device::Gpu, &why)) GTEST_SKIP() << why;            \
  } while (0)

// gpu-cell-sweep's largest one-block frame, from its policy.
std::size_t one_block_objects() {
  return find_broad("gpu-cell-sweep").policy()["one_block_objects"].get<std::size_t>();
}

std::vector<Pair> sorted(std::vector<Pair> v) {
  std::sort(v.begin(), v.end());
  return v;
}

// Every frame in order through `strategy` and through a CPU strategy (brute force unless the scene
// is too large for it; the CPU strategies are checked against brute force in their own tests).
void expect_brute_force_candidates(const Replay& replay, const BroadStrategy& strategy, const StrategyOptions& options,
                                   const std::string& what, const std::string& cpu = kReferenceBroad) {
  auto reference = find_broad(cpu).make(options);
  auto gpu = strategy.make(options);
  reference->prepare(replay.geometry);
  gpu->prepare(replay.geometry);
  std::vector<Pair> expected, got;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    reference->find_pairs(replay.frame(f), expected);
    gpu->find_pairs(replay.frame(f), got);
    for (const Pair& p : got) ASSERT_LT(p.i, p.j) << strategy.name << " " << what;
    got = sorted(got);
    ASSERT_TRUE(std::adjacent_find(got.begin(), got.end()) == got.end())
        << strategy.name << " " << what << ": a pair twice";
    ASSERT_EQ(got, sorted(expected)) << strategy.name << " " << what << " frame " << f;
  }
}

TEST(GpuBroad, SameCandidatesAsBruteForceSlowAndFast) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription slow = test::random_scene(seed, 600, 10, 1.5);
  SceneDescription fast = slow;
  fast.motion = MotionModel::Brownian;
  fast.brownian_sigma = 3.0;  // objects pass each other every frame: odd-even must do real work
  const Replay slow_run = record(slow), fast_run = record(fast);
  for (const BroadStrategy* s : gpu_broad())
    for (BoundsKind bounds : {BoundsKind::Cube, BoundsKind::Tight}) {
      StrategyOptions options;
      options.bounds = bounds;
      expect_brute_force_candidates(slow_run, *s, options, "slow");
      expect_brute_force_candidates(fast_run, *s, options, "fast");
    }
}

TEST(GpuBroad, EveryPolicyGivesTheSameCandidates) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 1500, 4, 2.0));
  for (const BroadStrategy* s : gpu_broad()) {
    for (int block : {32, 64, 128, 256, 512, 1024}) {
      StrategyOptions options;
      options.block_size = block;
      expect_brute_force_candidates(replay, *s, options, "block " + std::to_string(block));
    }
    for (int axis : {-1, 0, 1, 2}) {
      StrategyOptions options;
      options.values["sweep-axis"] = std::to_string(axis);
      expect_brute_force_candidates(replay, *s, options, "axis " + std::to_string(axis));
    }
    // A pair buffer of one pair must grow, never drop, with a captured frame captured again.
    for (bool graphs : {true, false}) {
      StrategyOptions tiny;
      tiny.pair_capacity = 1;
      tiny.graphs = graphs;
      expect_brute_force_candidates(replay, *s, tiny,
                                    std::string("pair capacity 1, graphs ") + (graphs ? "on" : "off"));
    }
  }
  // gpu-cell-sweep's thread per object, thread per object and column, and warp per object (the
  // default, auto, picks one of them by the frame's size): the same pairs, whatever the block and
  // buffer.
  for (int threads : {1, 5, 32})
    for (int block : {32, 256})
      for (std::size_t capacity : {std::size_t(1), std::size_t(1) << 16}) {
        StrategyOptions sweep;
        sweep.values["sweep-threads"] = std::to_string(threads);
        sweep.block_size = block;
        sweep.pair_capacity = capacity;
        expect_brute_force_candidates(replay, find_broad("gpu-cell-sweep"), sweep,
                                      std::to_string(threads) + " threads an object, block " + std::to_string(block) +
                                          ", capacity " + std::to_string(capacity));
      }
  // One block, with a pair buffer that must grow. Under the sanitizers one of these (its kernel is
  // the same in all four): racecheck tracks its 225 KB of shared memory (with one block on in all
  // of gpu-cell-sweep's frames, this test ran past its time limit under racecheck).
  for (bool graphs : {true, false})
    for (std::size_t capacity : {std::size_t(1), std::size_t(1) << 16}) {
      if (test::sanitizing() && !(graphs && capacity == 1)) continue;
      StrategyOptions options;
      options.values["one-block"] = "on";
      options.graphs = graphs;
      options.pair_capacity = capacity;
      expect_brute_force_candidates(replay, find_broad("gpu-cell-sweep"), options,
                                    std::string("one block, graphs ") + (graphs ? "on" : "off") + ", capacity " +
                                        std::to_string(capacity));
    }
}

// One block at its limit: every slot of its sort holds an object, and the column starts table is
// as long as a plan of that many boxes makes it.
TEST(GpuBroad, OneBlockTakesItsLargestFrame) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (std::size_t objects : {std::size_t(one_block_objects()) - 1, std::size_t(one_block_objects())}) {
    const Replay replay = record(test::random_scene(seed, objects, 3, 2.0));
    StrategyOptions options;
    options.values["one-block"] = "on";
    expect_brute_force_candidates(replay, find_broad("gpu-cell-sweep"), options,
                                  "one block, " + std::to_string(objects) + " objects");
  }
}

TEST(GpuBroad, ProfilesCountWhatRan) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 800, 6, 1.5);
  scene.motion = MotionModel::Brownian;
  scene.brownian_sigma = 2.0;  // objects pass each other: the odd-even sort has real repairs to make
  const Replay replay = record(scene);
  for (const BroadStrategy* s : gpu_broad()) {
    StrategyOptions direct, graphed;
    direct.graphs = false;
    auto a = s->make(direct), b = s->make(graphed);
    a->prepare(replay.geometry);
    b->prepare(replay.geometry);
    std::vector<Pair> pa, pb;
    std::size_t most_passes = 0;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      a->find_pairs(replay.frame(f), pa);
      b->find_pairs(replay.frame(f), pb);
      const auto da = a->last_profile(), db = b->last_profile();
      ASSERT_TRUE(da && db) << s->name;
      // Each launch site's tally against the nodes of the captured graph: the same operations.
      EXPECT_EQ(da->device_operations, db->device_operations) << s->name << " frame " << f;
      EXPECT_EQ(da->host_submissions, da->device_operations) << s->name << " frame " << f;
      EXPECT_GT(da->transfer_seconds, 0.0) << s->name;
      EXPECT_GT(db->device_seconds, 0.0) << s->name;
      if (s->name != "gpu-odd-even" && f > 0) {
        EXPECT_LT(db->host_submissions, da->host_submissions) << s->name << " frame " << f << ": a graph is one launch";
        EXPECT_EQ(db->host_submissions, pb.empty() ? 2u : 3u) << s->name << " frame " << f << ": upload, graph, pairs";
      }
      most_passes = std::max(most_passes, da->sort_passes);
      EXPECT_EQ(sorted(pa), sorted(pb)) << s->name << " frame " << f;
    }
    // Two passes only find the order sorted already; objects that passed each other need more.
    if (s->name == "gpu-odd-even") EXPECT_GT(most_passes, 2u) << "objects passed each other, yet no pass swapped";
    else EXPECT_EQ(most_passes, 0u) << s->name;
  }
}

TEST(GpuBroad, LargeScenesSortCorrectly) {
  // Enough objects for many merge levels and several radix passes' worth of blocks. The brute force
  // sorts nothing and would cost 2.5G box tests a frame under the sanitizers, so it sits this out.
  SKIP_WITHOUT_GPU_STRATEGIES();
  BrownianOptions o;
  o.objects = 70000;
  o.triangles = 8;
  o.frames = 3;
  o.seed = test::test_seed();
  COLLIDE_SEED_TRACE(o.seed);
  const Replay replay = record_motion(make_brownian(o));
  for (const BroadStrategy* s : gpu_broad())
    if (s->name != "gpu-brute") expect_brute_force_candidates(replay, *s, {}, "70K objects", "sort-sweep");
}

// A replay tells each frame the next (--upload-ahead): where its poses are registered with the
// device, the next frame's go up while this frame is detected; where not, each frame's are staged
// in slices. The candidates are the CPU's either way (sort-sweep's, from the same boxes), also where
// the frame that comes is not the one announced (the upload ahead is then dropped), with several
// slices (more than 64K objects).
TEST(GpuBroad, PosesUploadedAheadGiveTheSameCandidates) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  BrownianOptions o;
  o.objects = test::sanitizing() ? 70000 : 140000;
  o.triangles = 8;
  o.frames = 4;
  o.seed = test::test_seed();
  COLLIDE_SEED_TRACE(o.seed);
  const Replay replay = record_motion(make_brownian(o));
  // Frames in order, announced truly, except that frame 1 announces frame 0 and frame 3 comes after
  // frame 2 announced it twice over (2, then 3 again).
  const std::vector<std::pair<std::size_t, std::size_t>> order = {{0, 1}, {1, 0}, {2, 3}, {3, 3}, {3, 2}, {2, 1}};
  // The CPU's candidates, frame by frame: the poses on the host, whether or not registered.
  std::vector<std::vector<Pair>> cpu(replay.frame_count());
  {
    auto sweep = find_broad("sort-sweep").make({});
    sweep->prepare(replay.geometry);
    for (std::size_t f = 0; f < cpu.size(); ++f) {
      sweep->find_pairs(replay.frame(f), cpu[f]);
      cpu[f] = sorted(cpu[f]);
      ASSERT_FALSE(cpu[f].empty()) << "a scene whose frames have candidates";
    }
  }
  for (bool pin : {true, false})
    for (const char* name : {"gpu-cell-sweep", "gpu-radix"}) {
      const PinnedPoses pinned(replay.poses, pin);
      ASSERT_EQ(pinned.pinned(), pin) << "this machine locks the replay's poses";
      StrategyOptions up_ahead;
      up_ahead.upload_ahead = true;
      auto ahead = find_broad(name).make(up_ahead);
      ahead->prepare(replay.geometry);
      for (const auto& [frame, next] : order) {
        SCOPED_TRACE(std::string(name) + (pin ? ", registered" : ", staged") + ", frame " + std::to_string(frame) +
                     ", announcing " + std::to_string(next));
        const Candidates got = ahead->find(pinned.frame(replay.frame(frame), replay.frame(next)), Handoff::Host);
        ASSERT_EQ(sorted({got.host_pairs.begin(), got.host_pairs.end()}), cpu[frame]);
        const auto profile = ahead->last_profile();
        ASSERT_TRUE(profile.has_value());
        EXPECT_GT(profile->transfer_seconds, 0) << "the poses' upload is timed wherever it ran";
      }
    }
  // A replay held in a rigid form goes up in it as it is, this frame's and the next one's ahead: the
  // same candidates as the same form staged frame by frame (the same device poses, bit for bit).
  for (PoseUpload form : {PoseUpload::Rigid, PoseUpload::RigidFloat}) {
    StrategyOptions options;
    options.pose_upload = form;
    const PinnedPoses pinned(replay.poses, true, form);
    ASSERT_TRUE(pinned.pinned()) << "this machine locks the replay's rigid form";
    ASSERT_NE(pinned.frame(replay.frame(1), replay.frame(2)).next_rigid, nullptr);
    auto staged = find_broad("gpu-cell-sweep").make(options);
    auto held = find_broad("gpu-cell-sweep").make(options);
    staged->prepare(replay.geometry);
    held->prepare(replay.geometry);
    for (const auto& [frame, next] : order) {
      SCOPED_TRACE(std::string(to_string(form)) + ", frame " + std::to_string(frame) + ", announcing " +
                   std::to_string(next));
      const Candidates want = staged->find({replay.frame(frame), nullptr, replay.frame(next)}, Handoff::Host);
      const std::vector<Pair> expected = sorted({want.host_pairs.begin(), want.host_pairs.end()});
      const Candidates got = held->find(pinned.frame(replay.frame(frame), replay.frame(next)), Handoff::Host);
      ASSERT_EQ(sorted({got.host_pairs.begin(), got.host_pairs.end()}), expected);
      const auto profile = held->last_profile();
      ASSERT_TRUE(profile.has_value());
      EXPECT_GT(profile->transfer_seconds, 0) << "the held form's upload is timed";
      EXPECT_EQ(profile->host_stage_seconds, 0) << "nothing staged: the form was held";
    }
  }
}

TEST(GpuBroad, AwkwardLayoutsGiveBruteForceCandidates) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, replay] : test::awkward_layouts(seed)) {
    for (const BroadStrategy* s : gpu_broad()) expect_brute_force_candidates(replay, *s, {}, name);
    // Auto picks one of gpu-cell-sweep's sweeps by the frame's size: the other two as well.
    for (int threads : {1, 5, 32}) {
      StrategyOptions sweep;
      sweep.values["sweep-threads"] = std::to_string(threads);
      expect_brute_force_candidates(replay, find_broad("gpu-cell-sweep"), sweep,
                                    name + ", " + std::to_string(threads) + " threads an object");
    }
  }
}

// Layouts that collapse a Morton grid (gpu-lbvh's codes), two frames of cubes each: many boxes on
// three codes; a cluster beside a far outlier, which puts the whole cluster in one cell, so that
// its tree is shaped by the objects' places in sorted order alone; and every count from 3 to 9 (the
// smallest trees of each shape) at one point and in a row of boxes that touch, then overlap; and a
// few large boxes over a crowd. Each also with the large boxes walked and swept with the rest.
TEST(GpuBroad, CollapsedMortonGridsGiveBruteForceCandidates) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const auto layout = [](std::size_t n, auto&& place) {
    Replay r;
    r.geometry.meshes = {mesh_from_spec({{"generator", "cube"}, {"half_side", 0.5}}, "test", "")};
    r.geometry.object_mesh.assign(n, 0);
    for (std::size_t frame = 0; frame < 2; ++frame)
      for (std::size_t i = 0; i < n; ++i)
        r.poses.push_back(make_similarity_pose(Mat3<double>::identity(), 1.0, place(i, frame)));
    return r;
  };
  std::vector<std::pair<std::string, Replay>> layouts;
  layouts.emplace_back("three points", layout(1200, [](std::size_t i, std::size_t f) {
                         return Vec3<double>{0.75 * double(i % 3) + double(f), 0, 0};
                       }));
  layouts.emplace_back("a cluster and a far outlier", layout(2000, [&](std::size_t i, std::size_t f) {
                         if (i == 1000) return Vec3<double>{1e12, -1e12, 1e12};
                         const auto u = [&](int k) { return 30 * uniform(seed, i, 100 * f + k); };
                         return Vec3<double>{u(0), u(1), u(2)};
                       }));
  const double r = bounding_sphere(make_cube(0.5)).radius;
  for (std::size_t n = 3; n <= 9; ++n) {
    layouts.emplace_back(std::to_string(n) + " at one point", layout(n, [](std::size_t, std::size_t) {
                           return Vec3<double>{1, 2, 3};
                         }));
    layouts.emplace_back(std::to_string(n) + " in a row", layout(n, [r](std::size_t i, std::size_t f) {
                           return Vec3<double>{(f == 0 ? 2 * r : 1.5 * r) * double(i), 0, 0};
                         }));
  }
  // Three large boxes among small ones, two of them overlapping, and a small box at the frame's far
  // corner: the boxes a sweep or a walk leaves out meet each other once and the rest directly, and
  // the corner's own code stays below theirs.
  {
    Replay big = layout(1500, [&](std::size_t i, std::size_t f) {
      const auto u = [&](int k) { return 60 * uniform(seed, i, 100 * f + k); };
      return Vec3<double>{u(0), u(1), u(2)};
    });
    for (std::size_t frame = 0; frame < 2; ++frame) {
      Pose* poses = big.poses.data() + frame * 1500;
      poses[0] = make_similarity_pose(Mat3<double>::identity(), 30.0, {20, 20, 20});
      poses[1] = make_similarity_pose(Mat3<double>::identity(), 30.0, {45, 30, 25 + double(frame)});
      poses[2] = make_similarity_pose(Mat3<double>::identity(), 20.0, {-40, -40, -40});
      poses[3] = make_similarity_pose(Mat3<double>::identity(), 1.0, {90, 90, 90});
    }
    layouts.emplace_back("large boxes over a crowd", std::move(big));
  }
  for (const auto& [name, replay] : layouts) {
    for (const BroadStrategy* s : gpu_broad()) expect_brute_force_candidates(replay, *s, {}, name);
    StrategyOptions in_grid;
    in_grid.values["large-boxes"] = "in-grid";
    for (const char* s : {"gpu-cell-sweep", "gpu-lbvh"})
      expect_brute_force_candidates(replay, find_broad(s), in_grid, name + ", large boxes with the rest");
  }
}

// The scene families (a terrain and a pile's floor far larger than the objects, sizes over decades,
// clusters, big meshes), six frames each: the plans a frame reuses from the one before, with large
// boxes left out of the grid and without.
TEST(GpuBroad, FamilyScenesGiveBruteForceCandidates) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, scene] : test::family_scenes(seed, test::test_frames(6))) {
    const Replay replay = record(scene);
    for (const BroadStrategy* s : gpu_broad()) expect_brute_force_candidates(replay, *s, {}, name);
    StrategyOptions in_grid;
    in_grid.values["large-boxes"] = "in-grid";
    for (const char* s : {"gpu-cell-sweep", "gpu-lbvh"})
      expect_brute_force_candidates(replay, find_broad(s), in_grid, name + ", large boxes with the rest");
  }
}

TEST(GpuBroad, TouchingBoxesAndTinyScenes) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  Replay replay;
  replay.geometry.meshes = {mesh_from_spec({{"generator", "cube"}, {"half_side", 1.0}}, "test", "")};
  for (int k = 0; k < 27; ++k) {
    replay.geometry.object_mesh.push_back(0);
    replay.poses.push_back(
        make_similarity_pose(Mat3<double>::identity(), 1.0, {2.0 * (k % 3), 2.0 * (k / 3 % 3), 2.0 * (k / 9)}));
  }
  StrategyOptions tight;
  tight.bounds = BoundsKind::Tight;
  for (const BroadStrategy* s : gpu_broad()) expect_brute_force_candidates(replay, *s, tight, "touching lattice");
  // One object and two objects: the smallest sorts and sweeps.
  for (std::size_t n : {1u, 2u}) {
    Replay small;
    small.geometry.meshes = replay.geometry.meshes;
    small.geometry.object_mesh.assign(n, 0);
    small.poses.assign(replay.poses.begin(), replay.poses.begin() + n);
    for (const BroadStrategy* s : gpu_broad())
      expect_brute_force_candidates(small, *s, tight, std::to_string(n) + " objects");
  }
}

TEST(GpuBroad, FullPipelineEqualsTheReference) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 6));
  const RunResult reference = run_replay(replay, test::reference_config());
  for (const BroadStrategy* s : gpu_broad())
    for (const auto& n : narrow_strategies()) {
      // Peers hold to the reference only away from their tolerances (tests/test_peers.cpp judges them).
      if (!test::runs_here(n) || n.peer) continue;
      EXPECT_EQ(run_replay(replay, test::config(s->name, n.name)).frames, reference.frames)
          << s->name << " x " << n.name;
    }
}

TEST(GpuBroad, VCollideSampleEqualsTheReference) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  const Replay replay = test::vcollide_sample_for_gpu_tests(load_vcollide(dir + "/obj20.inp", dir + "/trans", 20));
  const RunResult reference = run_replay(replay, test::reference_config());
  // The whole pipeline with V-Collide's cubes, the candidates alone with tight boxes: each GPU
  // broad phase runs the 100 frames twice (the CPU test covers every narrow phase).
  StrategyOptions tight;
  tight.bounds = BoundsKind::Tight;
  for (const BroadStrategy* s : gpu_broad()) {
    expect_brute_force_candidates(replay, *s, tight, "V-Collide sample, tight boxes");
    EXPECT_EQ(run_replay(replay, test::config(s->name, "obb-tree")).frames, reference.frames) << s->name;
  }
}

TEST(GpuBroad, BadPoliciesAreRefusedClearly) {
  SKIP_WITHOUT_GPU_STRATEGIES();
  StrategyOptions options;
  options.block_size = 100;
  for (const BroadStrategy* s : gpu_broad()) EXPECT_THROW(s->make(options), UnsupportedError) << s->name;
  StrategyOptions threads;
  threads.values["sweep-threads"] = "3";
  try {
    find_broad("gpu-cell-sweep").make(threads);
    ADD_FAILURE() << "gpu-cell-sweep took --sweep-threads 3";
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("--sweep-threads is 0, 1, 5 or 32, not '3'"), std::string::npos) << e.what();
  }
  // One block sweeps its own way, and holds at most one_block_objects().
  StrategyOptions both;
  both.values["one-block"] = "on";
  both.values["sweep-threads"] = "5";
  EXPECT_THROW(find_broad("gpu-cell-sweep").make(both), UnsupportedError);
  StrategyOptions one_block;
  one_block.values["one-block"] = "on";
  auto sweep = find_broad("gpu-cell-sweep").make(one_block);
  const Replay too_many = record(test::random_scene(test::test_seed(), one_block_objects() + 1, 1));
  try {
    sweep->prepare(too_many.geometry);
    ADD_FAILURE() << "gpu-cell-sweep took " << one_block_objects() + 1 << " objects in one block";
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("--one-block on takes frames of up to 4096 objects, not 4097"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace collide
