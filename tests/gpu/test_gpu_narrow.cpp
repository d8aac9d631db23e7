// GPU narrow phases against the CPU's at the same precision: the same colliding pairs with every
// broad phase (device hand-off and host candidates alike), meshes from 8 to 12,000 triangles,
// deep unbalanced trees, pairs never hit and pairs hit everywhere, stacks too shallow to finish.
// gpu-dfs runs the CPU's walk, so its work counters must equal the CPU's exactly. Without a GPU
// every test reports skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "generators/extreme.hpp"
#include "generators/families.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "gpu/device_pose.hpp"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "strategies/narrow/unmoved_policy.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;

std::vector<std::string> gpu_narrow() {
  std::vector<std::string> out;
  for (const auto& s : narrow_strategies())
    if (s.device == Device::Gpu) out.push_back(s.name);
  return out;
}

std::vector<std::string> gpu_broad() {
  std::vector<std::string> out;
  for (const auto& s : broad_strategies())
    if (s.device == Device::Gpu) out.push_back(s.name);
  return out;
}

#define SKIP_WITHOUT_GPU_NARROW()                                              \
  do {                                                                         \
    std::string why;                                                           \
    if (gpu_narrow().empty()) GTEST_SKIP() << "no GPU strategy in this build"; \
    if (!device_available(Device::Gpu, &why)) GTEST_SKIP() << why;             \
  } while (0)

// The CPU's answer at this precision: obb-tree, which the CPU tests hold equal to all-triangles.
RunResult cpu_answer(const Replay& replay, Precision p, const std::string& narrow = "obb-tree") {
  return run_replay(replay, config(kReferenceBroad, narrow, p));
}

// GPU narrow phases return their hits sorted: up to 4,096 by the publishing kernel's block (up to
// 1,024 in a quarter of its slots), above by CUB, after the frame's wait where the previous frame
// had few hits, before it (in room guessed from the previous frame) where it had many. Lattices of
// overlapping cubes (each meets its 26 neighbours): 6^3 have 1,940 hits, 8^3 5,068, 16^3 46,620.
// Frames in turn of all the candidates, all again (sorted ahead), half (ahead, room to spare), all
// (at 16^3 more hits than the guess: sorted again after the wait) and a quarter (at 6^3 the
// block's smaller sort); each the reference's pairs, sorted.
TEST(GpuNarrow, HitsComeBackSortedAndWhole) {
  SKIP_WITHOUT_GPU_NARROW();
  for (const int side : {6, 8, 16}) {
    if (side > 8 && test::sanitizing()) continue;
    Replay replay;
    replay.geometry.meshes = {make_cube(0.6)};
    for (int x = 0; x < side; ++x)
      for (int y = 0; y < side; ++y)
        for (int z = 0; z < side; ++z) {
          replay.geometry.object_mesh.push_back(0);
          replay.poses.push_back(
              make_similarity_pose(Mat3<double>::identity(), 1.0, {double(x), double(y), double(z)}));
        }
    std::vector<Pair> all;
    auto broad = find_broad(kReferenceBroad).make({});
    broad->prepare(replay.geometry);
    broad->find_pairs(replay.frame(0), all);
    std::reverse(all.begin(), all.end());  // no help from the input's order
    const std::vector<Pair> half(all.begin(), all.begin() + all.size() / 2);
    const std::vector<Pair> quarter(all.begin(), all.begin() + all.size() / 4);
    auto reference = find_narrow("obb-tree").make({});
    reference->prepare(replay.geometry);
    const auto reference_hits = [&](const std::vector<Pair>& candidates) {
      std::vector<Pair> hits;
      reference->collide(replay.frame(0), candidates, hits);
      std::sort(hits.begin(), hits.end());
      return hits;
    };
    const std::vector<Pair> all_hits = reference_hits(all), half_hits = reference_hits(half),
                            quarter_hits = reference_hits(quarter);
    // The paths each side's frames take, as above.
    if (side == 6) {
      ASSERT_GT(half_hits.size(), 1024u);  // the publishing block's sort of all its slots
      ASSERT_LE(all_hits.size(), 4096u);
      ASSERT_LE(quarter_hits.size(), 1024u);  // and of a quarter of them
    } else if (side == 8) {
      ASSERT_GT(all_hits.size(), 4096u);
      ASSERT_LE(half_hits.size(), 4096u);  // the last frame sorted after its wait
    } else {
      ASSERT_GT(half_hits.size(), 4096u);
      ASSERT_LT(half_hits.size() + half_hits.size() / 4, all_hits.size());  // the last frame's guess short
    }
    for (const std::string& name : gpu_narrow()) {
      auto narrow = find_narrow(name).make({});
      EXPECT_TRUE(find_narrow(name).sorts_its_pairs) << name << ": the pipeline checks no GPU narrow phase's order";
      narrow->prepare(replay.geometry);
      const std::vector<const std::vector<Pair>*> frames{&all, &all, &half, &all, &quarter};
      for (std::size_t frame = 0; frame < frames.size(); ++frame) {
        std::vector<Pair> got;
        narrow->collide(replay.frame(0), *frames[frame], got);
        EXPECT_TRUE(std::is_sorted(got.begin(), got.end())) << name << " side " << side << " frame " << frame;
        const std::vector<Pair>& expected = frames[frame] == &half      ? half_hits
                                            : frames[frame] == &quarter ? quarter_hits
                                                                        : all_hits;
        EXPECT_EQ(got, expected) << name << " side " << side << " frame " << frame;
      }
    }
  }
}

// Chained frames (the narrow phase's work queued behind the broad phase's, the count read on the
// device): a lattice of overlapping cubes has many more candidates than the first frame's launch
// is sized for (the kernels loop over the rest: gpu-all-triangles in auto's layout, spread at this
// size, and in the pooled one too, whose warps take batches of 32) and more hits than come back
// with the tally; a pair buffer of one overflows, and the frame is decided again. Chained or not,
// the CPU's pairs.
TEST(GpuNarrow, ChainedFramesGiveTheCpusPairs) {
  SKIP_WITHOUT_GPU_NARROW();
  const int side = test::sanitizing() ? 6 : 12;
  Replay replay;
  replay.geometry.meshes = {make_cube(0.6)};
  for (int frame = 0; frame < 2; ++frame)  // the second frame a little closer: more contacts
    for (int x = 0; x < side; ++x)
      for (int y = 0; y < side; ++y)
        for (int z = 0; z < side; ++z) {
          if (frame == 0) replay.geometry.object_mesh.push_back(0);
          const double spacing = frame == 0 ? 1.1 : 0.9;
          replay.poses.push_back(make_similarity_pose(Mat3<double>::identity(), 1.0,
                                                      {spacing * x, spacing * y, spacing * z + 0.01 * (x % 3)}));
        }
  const RunResult expected = cpu_answer(replay, Precision::Double);
  ASSERT_GT(test::total_pairs(expected), 2048u);
  // Under the sanitizers, two broad phases: chaining is their base class's, the same for all.
  std::vector<std::string> broads = gpu_broad();
  if (test::sanitizing()) broads = {"gpu-cell-sweep", "gpu-brute"};
  for (const std::string& broad : broads)
    for (const std::string& narrow : gpu_narrow())
      for (const std::string layout : {"auto", "pooled"})
        for (bool chain : {true, false})
          for (std::size_t capacity : {std::size_t(1) << 16, std::size_t(1)}) {
            if (layout != "auto" && narrow != "gpu-all-triangles") continue;
            PipelineConfig c = config(broad, narrow);
            if (layout != "auto") c.options.values["triangle-layout"] = layout;
            c.options.chain_phases = chain;
            c.options.pair_capacity = capacity;
            const std::string what = broad + " x " + narrow + " " + layout + (chain ? " chained" : " unchained") +
                                     ", pair capacity " + std::to_string(capacity);
            const RunResult got = run_replay(replay, c);
            EXPECT_EQ(got.frames, expected.frames) << what;
            const bool can_chain = chain && find_narrow(narrow).takes.queued;
            for (const FrameStats& st : got.stats) {
              EXPECT_EQ(st.phases_chained, can_chain) << what;
              ASSERT_TRUE(st.narrow_profile.has_value()) << what;
              // Chained, the broad phase waits for nothing but an overflow: once, to emit again
              // into a larger buffer (the second frame's 77,868 candidates do not fit 65,536); and
              // gpu-odd-even's host reads between batches of passes whether they swapped.
              if (can_chain && capacity > 1 && broad != "gpu-odd-even") {
                EXPECT_EQ(st.broad_profile->host_waits, st.candidates > capacity ? 1u : 0u) << what;
              }
            }
          }
}

// Poses sent rigid (--pose-upload rigid, rigid-float) are the poses the device rebuilds from them,
// and nothing else: a pipeline given them gives, bit for bit, the pairs it gives from those rebuilt
// poses sent as they are (gpu::device_poses_of, the host's account of the rebuilding). Two slices
// of poses; in the second frame a mirror image in the second slice, which goes up affine from
// there. Chained (the broad phase's poses) and after a CPU broad phase (the narrow phase's own).
TEST(GpuNarrow, RigidPosesGiveThePairsOfThePosesTheyRebuild) {
  SKIP_WITHOUT_GPU_NARROW();
  BrownianOptions o;
  o.objects = gpu::kPoseSlice + 4000;
  o.triangles = 8;
  o.frames = 2;
  o.seed = test::test_seed();
  COLLIDE_SEED_TRACE(o.seed);
  Replay replay = record_motion(make_brownian(o));
  Pose& mirrored = replay.poses[o.objects + gpu::kPoseSlice + 10];
  mirrored.affine.linear = -1.0 * mirrored.affine.linear;
  for (PoseUpload form : {PoseUpload::Rigid, PoseUpload::RigidFloat}) {
    Replay rebuilt = replay;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      const std::vector<gpu::DevicePose> device = gpu::device_poses_of(replay.frame(f), form);
      for (std::size_t i = 0; i < device.size(); ++i)
        rebuilt.poses[f * o.objects + i] = {device[i].affine, device[i].scale != 0, device[i].scale, device[i].stretch};
    }
    for (const auto& [broad, narrow] :
         {std::pair{"gpu-cell-sweep", "gpu-all-triangles"}, std::pair{"cell-sweep", "gpu-warp"}}) {
      const std::string what = std::string(to_string(form)) + ", " + broad + " + " + narrow;
      PipelineConfig sent_rigid = config(broad, narrow);
      sent_rigid.options.pose_upload = form;
      const RunResult expected = run_replay(rebuilt, config(broad, narrow));
      ASSERT_GT(test::total_pairs(expected), 0u) << what;
      EXPECT_EQ(run_replay(replay, sent_rigid).frames, expected.frames) << what;
    }
  }
}

TEST(GpuNarrow, EveryBroadAndNarrowPairEqualsTheCpuAtEachPrecision) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 4, 1.5));
  std::vector<std::string> broads = gpu_broad();
  broads.push_back("sort-sweep");  // candidates from the host
  for (Precision p : {Precision::Double, Precision::Float}) {
    const RunResult expected = cpu_answer(replay, p);
    ASSERT_GT(test::total_pairs(expected), 0u);
    for (const std::string& narrow : gpu_narrow())
      for (const std::string& broad : broads) {
        const RunResult got = run_replay(replay, config(broad, narrow, p));
        EXPECT_EQ(got.frames, expected.frames) << broad << " x " << narrow << " " << to_string(p);
        const bool gpu_pair = find_broad(broad).device == Device::Gpu;
        for (const FrameStats& s : got.stats) {
          EXPECT_EQ(s.pairs_stayed_on_device, gpu_pair) << broad << " x " << narrow;
          ASSERT_TRUE(s.narrow_profile.has_value()) << narrow;
          EXPECT_GT(s.narrow_profile->device_operations, 0u) << narrow;
        }
      }
  }
}

TEST(GpuNarrow, DepthFirstDoesExactlyTheCpuWalksWork) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 3, 1.5));
  for (Precision p : {Precision::Double, Precision::Float}) {
    const RunResult cpu = run_replay(replay, config("sort-sweep", "obb-tree", p));
    const RunResult gpu = run_replay(replay, config("gpu-radix", "gpu-dfs", p));
    EXPECT_EQ(gpu.frames, cpu.frames);
    // The same walk in the same order with the same arithmetic: the same tests, pair by pair.
    EXPECT_EQ(gpu.counters.box_tests, cpu.counters.box_tests) << to_string(p);
    EXPECT_EQ(gpu.counters.triangle_tests, cpu.counters.triangle_tests) << to_string(p);
    EXPECT_EQ(gpu.counters.pairs_tested, cpu.counters.pairs_tested) << to_string(p);
    EXPECT_EQ(gpu.counters.max_pair_tests, cpu.counters.max_pair_tests) << to_string(p);
    // Every strategy decides every candidate once.
    for (const std::string& narrow : gpu_narrow()) {
      const RunResult run = run_replay(replay, config("gpu-radix", narrow, p));
      EXPECT_EQ(run.counters.pairs_tested, cpu.counters.pairs_tested) << narrow;
      EXPECT_GT(run.counters.triangle_tests, 0u) << narrow;
    }
  }
}

// gpu-warp's pairs of small meshes by every triangle pair (the default) or walked: the CPU's
// answers either way, in float and double, on a scene of meshes below the threshold (spheres of 60
// triangles, cubes of 12) and above it (tori of 120, blobs of 100); the walk tests boxes where the
// every-pair path tests none, so the two differ in their box tests.
TEST(GpuNarrow, SmallMeshesByEveryPairOrWalkedGiveTheCpusPairs) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 3, 1.5));
  for (Precision p : {Precision::Double, Precision::Float}) {
    const RunResult expected = cpu_answer(replay, p);
    ASSERT_GT(test::total_pairs(expected), 0u);
    for (const char* narrow : {"gpu-warp", "gpu-spheres"}) {
      PipelineConfig every = config("gpu-cell-sweep", narrow, p), walked = every;
      walked.options.values["small-meshes"] = "walk";
      const RunResult by_pairs = run_replay(replay, every), by_walk = run_replay(replay, walked);
      EXPECT_EQ(by_pairs.frames, expected.frames) << narrow << " " << to_string(p);
      EXPECT_EQ(by_walk.frames, expected.frames) << narrow << " walked " << to_string(p);
      EXPECT_LT(by_pairs.counters.box_tests, by_walk.counters.box_tests) << narrow << " " << to_string(p);
    }
  }
}

TEST(GpuNarrow, StacksTooShallowFallBackToTheBreadthFirstWalk) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 120, 3, 1.5));
  const RunResult expected = cpu_answer(replay, Precision::Double);
  for (const char* narrow : {"gpu-dfs", "gpu-warp"}) {
    PipelineConfig deep = config("gpu-cell-sweep", narrow);
    const RunResult normal = run_replay(replay, deep);
    EXPECT_EQ(normal.frames, expected.frames) << narrow;
    for (int depth : {1, 2, 3}) {
      PipelineConfig shallow = deep;
      shallow.options.values["stack-depth"] = std::to_string(depth);
      const RunResult run = run_replay(replay, shallow);
      EXPECT_EQ(run.frames, expected.frames) << narrow << " stack " << depth;
      EXPECT_EQ(run.counters.pairs_tested, normal.counters.pairs_tested) << narrow << " stack " << depth;
      // gpu-dfs's fallback must have run (a stack of 3 fills three levels down): each level of the
      // breadth-first walk is three device operations more. gpu-warp's stack is 16 times larger.
      std::size_t normal_ops = 0, shallow_ops = 0;
      for (const auto& s : normal.stats) normal_ops += s.narrow_profile->device_operations;
      for (const auto& s : run.stats) shallow_ops += s.narrow_profile->device_operations;
      if (narrow == std::string("gpu-dfs")) {
        EXPECT_GT(shallow_ops, normal_ops) << narrow << " stack " << depth;
      }
    }
  }
  StrategyOptions bad;
  bad.values["stack-depth"] = "65";  // past the deepest stack compiled
  EXPECT_THROW(find_narrow("gpu-dfs").make(bad), UnsupportedError);
  bad.values["stack-depth"] = "0";
  EXPECT_THROW(find_narrow("gpu-warp").make(bad), UnsupportedError);
  bad.values["stack-depth"] = "8";
  bad.block_size = 48;
  EXPECT_THROW(find_narrow("gpu-bfs").make(bad), UnsupportedError);
}

// Triangles strung along a line at geometrically growing spacing: every mean split cuts off the
// few farthest, so the tree is three times as deep as a balanced one (24 levels for 160).
Mesh unbalanced_strip(std::size_t triangles) {
  Mesh mesh;
  double x = 0, step = 0.01;
  for (std::size_t k = 0; k < triangles; ++k) {
    mesh.push_back({{{x, 0, 0}, {x + 0.005, 0.3, 0}, {x, 0, 0.3}}});
    x += step;
    step *= 1.5;
  }
  return mesh;
}

TEST(GpuNarrow, LargeDeepAndUnbalancedMeshes) {
  SKIP_WITHOUT_GPU_NARROW();
  Replay replay;
  replay.geometry.meshes = {make_cube(1.0), make_uv_sphere(12000, 1.0), unbalanced_strip(160),
                            make_torus(2000, 1.0, 0.3)};
  const std::vector<uint32_t> meshes = {0, 1, 1, 2, 2, 3, 3, 1, 0};
  replay.geometry.object_mesh = meshes;
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  // Three frames of objects jittered around a cluster: spheres and strips cross, tori interlock.
  for (int frame = 0; frame < 3; ++frame)
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      const double angle = 6.283185307179586 * uniform(seed, i, 10 + frame);
      const Mat3<double> r{{{std::cos(angle), 0, std::sin(angle)}, {0, 1, 0}, {-std::sin(angle), 0, std::cos(angle)}}};
      const Vec3<double> at{0.9 * double(i % 3) + 0.3 * uniform(seed, i, frame), 0.9 * double(i / 3 % 3),
                            0.2 * uniform(seed, i, 20 + frame)};
      replay.poses.push_back(make_similarity_pose(r, 1.0, at));
    }
  const auto forest = build_forest<double>(replay.geometry.meshes);
  ASSERT_GE(forest.mesh_depth[2], 20u) << "the strip's tree should be unbalanced";
  ASSERT_GE(forest.mesh_depth[1], 14u);
  for (Precision p : {Precision::Double, Precision::Float}) {
    const RunResult expected = cpu_answer(replay, p);
    ASSERT_GT(test::total_pairs(expected), 0u);
    for (const std::string& narrow : gpu_narrow())
      for (int stack_depth : {32, 4}) {
        if (narrow == "gpu-all-triangles") continue;  // 24M triangle tests a pair on one thread: for small meshes
        PipelineConfig c = config("gpu-brute", narrow, p);
        if (narrow != "gpu-bfs") c.options.values["stack-depth"] = std::to_string(stack_depth);
        const RunResult got = run_replay(replay, c);
        EXPECT_EQ(got.frames, expected.frames) << narrow << " " << to_string(p) << " stack " << stack_depth;
      }
  }
}

// Big meshes (the scenes family): linked tori of hundreds of thousands of triangles a few
// thousandths of a radius apart, approaching until they touch; every tree walk agrees with the
// CPU's frame by frame, touching and not.
TEST(GpuNarrow, BigInterlockedMeshesGiveTheCpusPairs) {
  SKIP_WITHOUT_GPU_NARROW();
  BigMeshesOptions big;
  big.objects = 2;
  big.triangles = test::sanitizing() ? 20000 : 300000;
  big.shape = BigShape::Torus;
  big.frames = 24;
  big.seed = test::test_seed();
  COLLIDE_SEED_TRACE(big.seed);
  Replay replay = record_motion(make_big_meshes(big));
  replay = test::every_nth_frame(replay, test::sanitizing() ? 12 : 4);
  const RunResult expected = cpu_answer(replay, Precision::Double);
  std::size_t touching = 0;
  for (const auto& f : expected.frames) touching += f.empty() ? 0 : 1;
  ASSERT_GT(touching, 0u) << "the tori never touch";
  ASSERT_LT(touching, expected.frames.size()) << "the tori touch from the first frame";
  for (const std::string& narrow : gpu_narrow()) {
    if (narrow == "gpu-all-triangles") continue;  // O(T^2) a pair: for small meshes
    const RunResult got = run_replay(replay, config("gpu-cell-sweep", narrow, Precision::Double));
    EXPECT_EQ(got.frames, expected.frames) << narrow;
  }
}

// Interlocked tori that do not touch (their boxes overlap), and two copies of one sphere in the
// same place (every triangle touches its twin), and an empty mesh whose box is a point.
Replay never_and_everywhere() {
  Replay replay;
  replay.geometry.meshes = {make_torus(800, 1.0, 0.25), make_uv_sphere(500, 1.0), Mesh{}};
  replay.geometry.object_mesh = {0, 0, 1, 1, 2};
  const Mat3<double> flip{{{1, 0, 0}, {0, 0, -1}, {0, 1, 0}}};
  replay.poses = {make_similarity_pose(Mat3<double>::identity(), 1.0, {0, 0, 0}),
                  make_similarity_pose(flip, 1.0, {1, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {10, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {10, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {10, 0, 0})};
  return replay;
}

TEST(GpuNarrow, PairsNeverHitAndPairsHitEverywhere) {
  SKIP_WITHOUT_GPU_NARROW();
  const Replay replay = never_and_everywhere();
  for (Precision p : {Precision::Double, Precision::Float}) {
    const RunResult expected = cpu_answer(replay, p, kReferenceNarrow);
    ASSERT_EQ(expected.frames[0], (std::vector<Pair>{{2, 3}})) << "the tori must not touch, the twins must";
    for (const std::string& narrow : gpu_narrow()) {
      const RunResult got = run_replay(replay, config("gpu-brute", narrow, p));
      EXPECT_EQ(got.frames, expected.frames) << narrow << " " << to_string(p);
    }
  }
}

// gpu-all-triangles' layouts decide alike: a warp a pair (its full tests shared out or not), a
// thread a pair (batched or not), pooled, and the listed triangle pairs whose boxes overlap, the
// list holding all of them, a few, or almost none (a pair that does not fit is decided by its own
// thread; the list grows for the next frame); the warp, batched, pooled and spread kernels also
// capped at 128 registers. Meshes of 0 to 800 triangles: rows and a's triangles past one chunk.
// With Moller's interval test (`--tri-test moller`, double and float; conservative is the SAT's)
// every layout, uncapped with the whole list, and every other GPU narrow phase too.
TEST(GpuNarrow, EveryTriangleLayoutGivesTheCpusPairs) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay crowd = record(test::random_scene(seed, 150, 3, 1.5));
  const Replay twins = never_and_everywhere();
  // The layouts and the caps compiled, as the strategy declares them.
  const NarrowStrategy& at = find_narrow("gpu-all-triangles");
  std::vector<std::string> layouts;
  for (const OptionSpec& o : at.options)
    if (o.name == "triangle-layout") layouts = o.choices;
  ASSERT_EQ(layouts.size(), 7u);
  const Policy capped = at.policy()["compiled_capped"];
  ASSERT_EQ(capped.size(), 4u);
  const auto takes_cap = [&](const std::string& layout) {
    return std::find(capped.begin(), capped.end(), layout) != capped.end();
  };
  for (const Replay* replay : {&crowd, &twins})
    for (TriTest tri_test : {TriTest::Sat, TriTest::Moller})
      for (Precision p : {Precision::Double, Precision::Float, Precision::Conservative}) {
        const bool moller = tri_test == TriTest::Moller;
        if (moller && p == Precision::Conservative) continue;
        PipelineConfig reference = config(kReferenceBroad, "all-triangles", p);
        reference.options.triangle_test = tri_test;
        const RunResult expected = run_replay(*replay, reference);
        ASSERT_GT(test::total_pairs(expected), 0u);
        const std::string scene = std::string(moller ? " moller " : " sat ") + std::string(to_string(p)) +
                                  (replay == &twins ? " twins" : " crowd");
        if (moller)
          for (const std::string& narrow : gpu_narrow()) {
            PipelineConfig c = config("gpu-brute", narrow, p);
            c.options.triangle_test = tri_test;
            EXPECT_EQ(run_replay(*replay, c).frames, expected.frames) << narrow << scene;
          }
        for (const std::string& layout : layouts)
          for (std::size_t capacity : {std::size_t(0), std::size_t(1), std::size_t(100)})
            for (const std::string cap : {"0", "128"}) {
              if (layout == "auto" || (layout != "listed" && capacity) || (cap != "0" && !takes_cap(layout)) ||
                  (moller && (capacity || cap != "0")))
                continue;
              PipelineConfig c = config("gpu-brute", "gpu-all-triangles", p);
              c.options.triangle_test = tri_test;
              c.options.values["triangle-layout"] = layout;
              c.options.values["triangle-work-capacity"] = std::to_string(capacity);
              c.options.values["register-cap"] = cap;
              const std::string what = layout + " list " + std::to_string(capacity) + " registers " + cap + scene;
              const RunResult got = run_replay(*replay, c);
              EXPECT_EQ(got.frames, expected.frames) << what;
              EXPECT_EQ(got.counters.pairs_tested, expected.counters.pairs_tested) << what;
              // A thread a pair, batched or not, tests the CPU's triangle pairs in the CPU's order.
              if (layout == "thread" || layout == "batched") {
                EXPECT_EQ(got.counters.triangle_tests, expected.counters.triangle_tests) << what;
              }
            }
      }
  StrategyOptions uncompiled;
  uncompiled.values["register-cap"] = "64";
  EXPECT_THROW(find_narrow("gpu-all-triangles").make(uncompiled), UnsupportedError);
}

TEST(GpuNarrow, AllTrianglesTakesShearedPoses) {
  SKIP_WITHOUT_GPU_NARROW();
  for (double x : {3.4, 3.6}) {
    const Replay replay = test::sheared_cube_and_cube(x);
    const RunResult got = run_replay(replay, config("gpu-brute", "gpu-all-triangles"));
    EXPECT_EQ(got.frames[0].empty(), x > 3.5) << x;
    EXPECT_EQ(got.frames, run_replay(replay, config("brute-force", "all-triangles")).frames) << x;
  }
}

TEST(GpuNarrow, ExtremeScenesGiveTheCpusAnswersAtEachPrecision) {
  SKIP_WITHOUT_GPU_NARROW();
  for (const ExtremeScene& s : extreme_scenes())
    for (Precision p : {Precision::Double, Precision::Float}) {
      const RunResult expected = run_replay(s.replay, config(kReferenceBroad, "all-triangles", p));
      for (const std::string& narrow : gpu_narrow()) {
        const RunResult got = run_replay(s.replay, config("gpu-brute", narrow, p));
        EXPECT_EQ(got.frames, expected.frames) << s.name << " " << narrow << " " << to_string(p);
      }
    }
}

// gpu-all-triangles in world coordinates: the CPU's all-triangles in that frame, bit for bit.
TEST(GpuNarrow, WorldFrameGivesTheCpusAnswers) {
  SKIP_WITHOUT_GPU_NARROW();
  for (const ExtremeScene& s : extreme_scenes())
    for (Precision p : {Precision::Double, Precision::Float}) {
      PipelineConfig cpu = config(kReferenceBroad, "all-triangles", p),
                     gpu = config("gpu-brute", "gpu-all-triangles", p);
      cpu.options.frame = gpu.options.frame = Frame::World;
      EXPECT_EQ(run_replay(s.replay, gpu).frames, run_replay(s.replay, cpu).frames) << s.name << " " << to_string(p);
    }
}

// The bounded modes: conservative gives the answers of the CPU strategy computing the same thing
// (obb-tree for the tree walks, all-triangles for gpu-all-triangles: the same bounds in the same
// double arithmetic); filtered and exact give the oracle's, whether the candidates stay on the
// device (gpu-brute) or come from the host (linked-list).
TEST(GpuNarrow, ExtremeScenesGiveTheOracleInTheBoundedModes) {
  SKIP_WITHOUT_GPU_NARROW();
  std::size_t k = 0;
  std::string family;
  for (const ExtremeScene& s : extreme_scenes()) {
    // Under the sanitizer the first scene of each family and every fourth: 1,280 pipelines otherwise.
    const bool first_of_family = s.family != family;
    family = s.family;
    if (test::sanitizing() && !first_of_family && k++ % 4) continue;
    const RunResult oracle = run_replay(s.replay, config(kReferenceBroad, "all-triangles", Precision::Exact));
    for (const std::string& narrow : gpu_narrow()) {
      const std::string cpu = narrow == "gpu-all-triangles" ? "all-triangles" : "obb-tree";
      EXPECT_EQ(run_replay(s.replay, config("gpu-brute", narrow, Precision::Conservative)).frames,
                run_replay(s.replay, config(kReferenceBroad, cpu, Precision::Conservative)).frames)
          << s.name << " " << narrow;
      for (Precision p : {Precision::Filtered, Precision::Exact})
        for (const char* broad : {"gpu-brute", "linked-list"})
          EXPECT_EQ(run_replay(s.replay, config(broad, narrow, p)).frames, oracle.frames)
              << s.name << " " << narrow << " " << broad << " " << to_string(p);
    }
  }
}

TEST(GpuNarrow, VCollideSampleEqualsTheReference) {
  SKIP_WITHOUT_GPU_NARROW();
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  const Replay replay = test::vcollide_sample_for_gpu_tests(load_vcollide(dir + "/obj20.inp", dir + "/trans", 20));
  const RunResult reference = run_replay(replay, test::reference_config());
  ASSERT_GT(test::total_pairs(reference), 0u);
  for (const std::string& narrow : gpu_narrow())
    for (const char* broad : {"gpu-cell-sweep", "linked-list"}) {
      const RunResult got = run_replay(replay, config(broad, narrow));
      EXPECT_EQ(got.frames, reference.frames) << broad << " x " << narrow;
    }
}

// gpu-spheres decides two analytic spheres as spheres, a capsule and a capsule or a sphere as
// capsules, and every other pair as gpu-warp: the CPU's `spheres` answers, with every kind of
// candidate hand-off, on spheres of many sizes (small ones inside large ones too), on a scene where
// only one mesh of four is a sphere, and on capsules of many sizes among spheres.
TEST(GpuNarrow, AnalyticSpheresGiveTheCpusSpheres) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  BrownianOptions o;
  o.objects = 300;
  o.triangles = 80;
  o.density = 0.25;
  o.frames = test::test_frames(4);
  o.seed = seed;
  o.analytic_spheres = true;
  SceneDescription sizes = make_brownian(o);
  for (std::size_t i = 0; i < sizes.objects.size(); ++i) sizes.objects[i].scale *= 0.2 + 1.6 * uniform(3, i, 0);
  SceneDescription some = test::random_scene(seed, 150, test::test_frames(4));
  some.mesh_specs[0]["shape"] = "sphere";
  // Capsules of many sizes, a third of the objects spheres: capsule pairs decided as capsules.
  BrownianOptions c = o;
  c.analytic_spheres = false;
  c.mesh_spec = nlohmann::json{
      {"generator", "capsule"}, {"triangles", 80}, {"radius", 0.5}, {"half_length", 0.5}, {"shape", "capsule"}};
  SceneDescription capsules = make_brownian(c);
  capsules.mesh_specs.push_back(sphere_spec(80, 1.0, true));
  capsules.meshes.push_back(mesh_from_spec(capsules.mesh_specs.back(), "test", ""));
  for (std::size_t i = 0; i < capsules.objects.size(); ++i) {
    capsules.objects[i].scale *= 0.2 + 1.6 * uniform(5, i, 0);
    if (i % 3 == 0) capsules.objects[i].mesh = 1;
  }
  for (const auto& [name, replay] : std::vector<std::pair<std::string, Replay>>{
           {"many sizes", record(sizes)}, {"one mesh a sphere", record(some)}, {"capsules", record(capsules)}}) {
    SCOPED_TRACE(name);
    ASSERT_FALSE(replay.geometry.shapes.empty());
    for (Precision p : {Precision::Double, Precision::Exact}) {
      const RunResult expected = run_replay(replay, config(kReferenceBroad, "spheres", p));
      ASSERT_GT(test::total_pairs(expected), 0u);
      for (const char* broad : {"gpu-cell-sweep", "gpu-brute", "sort-sweep"}) {
        const RunResult got = run_replay(replay, config(broad, "gpu-spheres", p));
        EXPECT_EQ(got.frames, expected.frames) << broad << " " << to_string(p);
      }
    }
    // Decided as spheres in double whatever the mode: float gives double's answers, conservative
    // at least them.
    const RunResult in_double = run_replay(replay, config("gpu-cell-sweep", "gpu-spheres", Precision::Double));
    if (name != "one mesh a sphere") {
      EXPECT_EQ(in_double.counters.triangle_tests, 0u) << "a sphere or capsule pair takes no triangle test";
      EXPECT_GT(in_double.counters.pairs_tested, 0u);
      EXPECT_EQ(run_replay(replay, config("gpu-cell-sweep", "gpu-spheres", Precision::Float)).frames, in_double.frames);
    }
    const RunResult widened = run_replay(replay, config("gpu-cell-sweep", "gpu-spheres", Precision::Conservative));
    for (std::size_t f = 0; f < replay.frame_count(); ++f)
      EXPECT_TRUE(std::includes(widened.frames[f].begin(), widened.frames[f].end(), in_double.frames[f].begin(),
                                in_double.frames[f].end()))
          << "frame " << f;
  }
}

// gpu-spheres decides a pair of two analytic convex polytopes (or boxes, as the polytopes they are)
// in double and float as the CPU's `shapes` does, by the same test (--polytopes all): the CPU's
// answers, with every kind of candidate hand-off, no triangle test where every object is a polytope
// or a box, and in the bounded modes (which leave polytopes to the tree walk and the host) the exact
// answer. By default it decides boxes so and walks the other polytopes' triangles, which are the
// polytopes exactly: the same answers in double and exact, with triangle tests.
TEST(GpuNarrow, AnalyticPolytopesGiveTheCpusShapes) {
  SKIP_WITHOUT_GPU_NARROW();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay crowd = record(test::polytope_crowd(seed, 240));
  SceneDescription only = test::polytope_crowd(seed, 240);
  for (ObjectState& o : only.objects)
    if (o.mesh == 2 || o.mesh == 3) o.mesh = 0;  // the tori and blobs become polytopes
  const Replay shapes_only = record(only);
  const auto spheres = [](const char* polytopes, const std::string& broad, Precision p = Precision::Double) {
    PipelineConfig c = config(broad, "gpu-spheres", p);
    c.options.values["polytopes"] = polytopes;
    return c;
  };
  for (const char* polytopes : {"all", "boxes"}) {
    SCOPED_TRACE(std::string("--polytopes ") + polytopes);
    const bool all = std::string(polytopes) == "all";
    for (const auto& [name, replay] :
         std::vector<std::pair<std::string, const Replay*>>{{"among meshes", &crowd}, {"shapes only", &shapes_only}}) {
      SCOPED_TRACE(name);
      const RunResult expected = run_replay(*replay, config(kReferenceBroad, "shapes"));
      ASSERT_GT(test::total_pairs(expected), 50u);
      for (const char* broad : {"gpu-cell-sweep", "gpu-brute", "sort-sweep"}) {
        // The walk takes gpu-brute's candidates as it takes gpu-cell-sweep's: one device broad phase will do.
        if (!all && std::string(broad) == "gpu-brute") continue;
        EXPECT_EQ(run_replay(*replay, spheres(polytopes, broad)).frames, expected.frames) << broad;
      }
      if (all) {
        EXPECT_EQ(run_replay(*replay, spheres(polytopes, "gpu-cell-sweep", Precision::Float)).frames, expected.frames);
      }
      const RunResult exact = run_replay(*replay, config(kReferenceBroad, "shapes", Precision::Exact));
      EXPECT_EQ(run_replay(*replay, spheres(polytopes, "gpu-cell-sweep", Precision::Exact)).frames, exact.frames);
    }
    const RunResult decided = run_replay(shapes_only, spheres(polytopes, "gpu-cell-sweep"));
    if (all) EXPECT_EQ(decided.counters.triangle_tests, 0u) << "a pair of two polytopes takes no triangle test";
    else EXPECT_GT(decided.counters.triangle_tests, 0u) << "polytopes that are no boxes are walked";
    EXPECT_GT(decided.counters.pairs_tested, 100u);
  }
}

// A lattice of overlapping cubes (each meets its neighbours); from frame 1 on, the cubes of
// `moving` (by index) get a new jitter each frame and the others stay at their frame-0 pose.
Replay lattice_in_part_frozen(int side, std::size_t frames,
                              const std::function<bool(std::size_t, std::size_t)>& moving) {
  Replay replay;
  replay.geometry.meshes = {make_cube(0.6)};
  const std::size_t n = std::size_t(side) * side * side;
  replay.geometry.object_mesh.assign(n, 0);
  for (std::size_t f = 0; f < frames; ++f)
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t at_frame = f == 0 || moving(f, i) ? f : 0;
      const Vec3<double> base{0.9 * double(i % side), 0.9 * double(i / side % side), 0.9 * double(i / side / side)};
      const Vec3<double> jitter{0.05 * uniform(11, i, 3 * at_frame), 0.05 * uniform(11, i, 3 * at_frame + 1),
                                0.05 * uniform(11, i, 3 * at_frame + 2)};
      replay.poses.push_back(make_similarity_pose(Mat3<double>::identity(), 1.0, base + jitter));
    }
  return replay;
}

// The candidates of two objects whose poses are bit-identical to the frame before's, of broad
// phase `broad`, frame by frame.
std::vector<std::size_t> unmoved_candidates(const Replay& replay, const std::string& broad) {
  auto phase = find_broad(broad).make(StrategyOptions{});
  phase->prepare(replay.geometry);
  std::vector<std::size_t> out(replay.frame_count(), 0);
  std::vector<Pair> pairs;
  for (std::size_t f = 1; f < replay.frame_count(); ++f) {
    phase->find_pairs(replay.frame(f), pairs);
    for (const Pair& p : pairs)
      out[f] += same_pose_bits(replay.frame(f - 1)[p.i], replay.frame(f)[p.i]) &&
                same_pose_bits(replay.frame(f - 1)[p.j], replay.frame(f)[p.j]);
  }
  return out;
}

PipelineConfig with_static(PipelineConfig c, bool on) {
  c.options.keep_unmoved = on;
  return c;
}

// --static where the candidates stay on the device: the narrow phase marks the unmoved objects and
// answers each candidate of two of them from the last frame's hits; the pairs are those without it,
// frame by frame, with every GPU broad and narrow phase, in a bounded mode, and where the broad
// phase's buffer overflows (the frame's candidates come again: decided as the same frame).
TEST(GpuNarrow, UnmovedPairsKeepTheirAnswersOnTheDevice) {
  SKIP_WITHOUT_GPU_NARROW();
  const Replay replay = lattice_in_part_frozen(test::sanitizing() ? 5 : 7, test::test_frames(4),
                                               [](std::size_t, std::size_t i) { return i % 3 == 0; });
  const RunResult truth = run_replay(replay, with_static(config("cell-sweep", "obb-tree"), false));
  std::size_t kept_contacts = 0;
  for (std::size_t f = 1; f < replay.frame_count(); ++f)
    for (const Pair& p : truth.frames[f]) kept_contacts += p.i % 3 != 0 && p.j % 3 != 0;
  ASSERT_GT(kept_contacts, 0u) << "no contact between unmoved objects: the kept hits go untested";
  std::vector<std::string> broads = gpu_broad();
  if (test::sanitizing()) broads = {"gpu-cell-sweep", "gpu-brute"};
  for (const std::string& broad : broads) {
    const std::vector<std::size_t> may = unmoved_candidates(replay, broad);
    for (const std::string& narrow : gpu_narrow()) {
      SCOPED_TRACE(broad + " x " + narrow);
      const RunResult on = run_replay(replay, with_static(config(broad, narrow), true));
      const RunResult off = run_replay(replay, with_static(config(broad, narrow), false));
      EXPECT_EQ(on.frames, truth.frames);
      EXPECT_EQ(off.frames, truth.frames);
      for (std::size_t f = 0; f < replay.frame_count(); ++f) {
        EXPECT_TRUE(on.stats[f].pairs_stayed_on_device);
        EXPECT_EQ(on.stats[f].static_pairs, may[f]) << "frame " << f;
        EXPECT_EQ(off.stats[f].static_pairs, 0u) << "frame " << f;
      }
      EXPECT_GT(may.back(), 0u);
    }
  }
  const std::vector<std::size_t> may = unmoved_candidates(replay, "gpu-cell-sweep");
  PipelineConfig overflowing = with_static(config("gpu-cell-sweep", "gpu-warp"), true);
  overflowing.options.pair_capacity = 1;
  const RunResult again = run_replay(replay, overflowing);
  EXPECT_EQ(again.frames, truth.frames);
  for (std::size_t f = 0; f < replay.frame_count(); ++f) EXPECT_EQ(again.stats[f].static_pairs, may[f]) << f;
  const RunResult exact = run_replay(replay, with_static(config("gpu-cell-sweep", "gpu-warp", Precision::Exact), true));
  EXPECT_EQ(exact.frames, run_replay(replay, config(kReferenceBroad, "all-triangles", Precision::Exact)).frames);
  EXPECT_GT(exact.stats.back().static_pairs, 0u);
}

// Where every object moves, the watch stops after one comparison and looks again policy.probe_every
// frames later: a scene that comes to rest at frame 3 is answered from the frame after that look.
TEST(GpuNarrow, TheWatchForUnmovedObjectsStopsAndLooksAgain) {
  SKIP_WITHOUT_GPU_NARROW();
  const UnmovedPolicy policy;
  const std::size_t rests_from = 3, first_kept = rests_from + policy.probe_every;
  const Replay replay = lattice_in_part_frozen(4, first_kept + 3, [](std::size_t, std::size_t) { return true; });
  Replay resting = replay;
  const std::size_t n = replay.geometry.object_count();
  for (std::size_t f = rests_from; f < replay.frame_count(); ++f)
    std::copy_n(replay.poses.begin() + std::ptrdiff_t((rests_from - 1) * n), n,
                resting.poses.begin() + std::ptrdiff_t(f * n));
  const RunResult truth = run_replay(resting, with_static(config("cell-sweep", "obb-tree"), false));
  const RunResult on = run_replay(resting, with_static(config("gpu-cell-sweep", "gpu-warp"), true));
  EXPECT_EQ(on.frames, truth.frames);
  for (std::size_t f = 0; f < resting.frame_count(); ++f)
    EXPECT_EQ(on.stats[f].static_pairs, f < first_kept ? 0u : on.stats[f].candidates) << "frame " << f;
  EXPECT_GT(on.stats.back().candidates, 0u);
}

}  // namespace
}  // namespace collide
