// --static: a candidate of two objects whose poses are bit-identical to last frame's keeps last
// frame's answer. Every strategy pair gives the same pairs with it as without, frame by frame; it
// answers exactly the candidates it may (none on the first frame, none of an object moved by one
// ulp); and it stays out of the way where the candidates stay on the device.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "collide/unmoved.hpp"
#include "generators/families.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

struct Combination {
  std::string broad, narrow;
};

// Every broad x narrow pair that can run here and hands its candidates over on the host: the CPU
// ones (peers included: the cache holds each strategy to its own answers), GPU narrow phases after
// CPU broad phases, and CPU narrow phases after GPU broad phases (their candidates downloaded).
std::vector<Combination> host_handoff_combinations() {
  std::vector<Combination> out;
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies()) {
      const bool host = b.device == Device::Cpu || n.device == Device::Cpu;
      if (host && test::runs_here(b) && test::runs_here(n)) out.push_back({b.name, n.name});
    }
  return out;
}

PipelineConfig with_static(PipelineConfig c, bool on) {
  c.options.keep_unmoved = on;
  return c;
}

// The ground family with its resting objects fixed and touching the terrain (gap 0): most objects
// never move, some touch, and the rest fly about above them.
Replay resting_ground(uint64_t seed) {
  GroundOptions ground;
  ground.objects = 40;
  ground.terrain_triangles = 2000;
  ground.resting = 0.75;
  ground.gap = 0;
  ground.density = 0.15;
  ground.seed = seed;
  ground.frames = test::test_frames(4);
  SceneDescription scene = make_ground(ground);
  for (std::size_t i = 0; i < 30; ++i) scene.objects[i].fixed = true;
  return test::record(scene);
}

// A random crowded scene in which two objects of three stay at their first pose.
Replay mostly_frozen(uint64_t seed) { return test::mostly_frozen(test::record(test::random_scene(seed, 60, 4, 2.0))); }

std::vector<uint8_t> unmoved_in(const Replay& replay, std::size_t f) {
  std::vector<uint8_t> out(replay.geometry.object_count(), 0);
  if (f == 0) return out;
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = same_pose_bits(replay.frame(f - 1)[i], replay.frame(f)[i]);
  return out;
}

// What the cache may answer in frame f of a box broad phase: brute force's candidates of two unmoved
// objects that were candidates in frame f - 1 as well.
std::vector<std::size_t> answerable(const Replay& replay) {
  auto broad = find_broad(kReferenceBroad).make(StrategyOptions{});
  broad->prepare(replay.geometry);
  std::vector<std::size_t> out;
  std::vector<Pair> last, now;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    broad->find_pairs(replay.frame(f), now);
    std::sort(now.begin(), now.end());
    const std::vector<uint8_t> unmoved = unmoved_in(replay, f);
    std::size_t count = 0;
    for (const Pair& p : now) count += unmoved[p.i] && unmoved[p.j] && std::binary_search(last.begin(), last.end(), p);
    out.push_back(count);
    last.swap(now);
  }
  return out;
}

TEST(StaticPairs, EveryStrategyPairGivesTheSamePairsWithAndWithout) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, replay] : std::vector<std::pair<std::string, Replay>>{
           {"resting ground", resting_ground(seed)}, {"mostly frozen", mostly_frozen(seed)}}) {
    SCOPED_TRACE(name);
    const std::vector<std::size_t> may = answerable(replay);
    // The scene holds what the cache is for: candidates to keep, and among them pairs that collide.
    const RunResult reference = run_replay(replay, with_static(test::reference_config(), false));
    std::size_t kept_contacts = 0;
    for (std::size_t f = 1; f < replay.frame_count(); ++f) {
      const std::vector<uint8_t> unmoved = unmoved_in(replay, f);
      const auto& last = reference.frames[f - 1];
      for (const Pair& p : reference.frames[f])
        kept_contacts += unmoved[p.i] && unmoved[p.j] && std::binary_search(last.begin(), last.end(), p);
    }
    ASSERT_GT(kept_contacts, 0u) << "no contact between unmoved objects: the cache's colliding answers go untested";
    for (const Combination& c : host_handoff_combinations()) {
      SCOPED_TRACE(c.broad + " x " + c.narrow);
      const PipelineConfig config = test::config(c.broad, c.narrow);
      const RunResult off = run_replay(replay, with_static(config, false));
      const RunResult on = run_replay(replay, with_static(config, true));
      std::size_t answered = 0;
      for (std::size_t f = 0; f < replay.frame_count(); ++f) {
        ASSERT_EQ(on.frames[f], off.frames[f]) << "frame " << f;
        EXPECT_EQ(on.stats[f].candidates, off.stats[f].candidates) << "frame " << f;
        EXPECT_EQ(off.stats[f].static_pairs, 0u) << "frame " << f;
        answered += on.stats[f].static_pairs;
        if (!find_broad(c.broad).peer) {
          EXPECT_EQ(on.stats[f].static_pairs, may[f]) << "frame " << f;
        }
      }
      EXPECT_EQ(on.stats[0].static_pairs, 0u) << "the first frame has no frame before it";
      EXPECT_GT(answered, 0u);
    }
  }
}

TEST(StaticPairs, ARepeatedFrameIsAnsweredWhole) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay moving = test::record(test::random_scene(seed, 60, 1, 2.0));
  Replay twice = moving;
  twice.poses.insert(twice.poses.end(), moving.poses.begin(), moving.poses.end());
  const RunResult off = run_replay(twice, with_static(test::config("cell-sweep", "obb-tree"), false));
  const RunResult on = run_replay(twice, with_static(test::config("cell-sweep", "obb-tree"), true));
  ASSERT_GT(on.stats[1].candidates, 0u);
  EXPECT_GT(off.frames[1].size(), 0u);
  EXPECT_EQ(on.frames, off.frames);
  EXPECT_EQ(on.stats[0].static_pairs, 0u);
  EXPECT_EQ(on.stats[1].static_pairs, on.stats[1].candidates);
  // The narrow phase decided the first frame alone.
  EXPECT_EQ(on.counters.pairs_tested, on.stats[0].candidates);
  EXPECT_EQ(off.counters.pairs_tested, 2 * off.stats[0].candidates);
}

// Three unit cubes in a row, face on face: a (the middle one) touches b on its right and c on its
// left. Frame 1 moves b right by one ulp of its position, which parts it from a (the exact
// predicates see the gap); frame 2 repeats frame 1.
Replay cubes_one_ulp_apart() {
  Replay r;
  r.geometry.meshes = {make_cube(1.0)};
  r.geometry.object_mesh = {0, 0, 0};
  const Mat3<double> id = Mat3<double>::identity();
  const Pose a = make_similarity_pose(id, 1.0, {0, 0, 0}), c = make_similarity_pose(id, 1.0, {-2, 0, 0});
  const Pose b = make_similarity_pose(id, 1.0, {2, 0, 0});
  const Pose b_moved = make_similarity_pose(id, 1.0, {std::nextafter(2.0, 3.0), 0, 0});
  r.poses = {a, b, c, a, b_moved, c, a, b_moved, c};
  return r;
}

TEST(StaticPairs, AnObjectMovedByOneUlpIsDecidedAgain) {
  const Replay replay = cubes_one_ulp_apart();
  ASSERT_FALSE(same_pose_bits(replay.frame(0)[1], replay.frame(1)[1]));
  for (const char* narrow : {"all-triangles", "obb-tree"}) {
    SCOPED_TRACE(narrow);
    const PipelineConfig config = test::config(kReferenceBroad, narrow, Precision::Exact);
    const RunResult off = run_replay(replay, with_static(config, false));
    const RunResult on = run_replay(replay, with_static(config, true));
    // The ulp matters: touching, then apart. Kept from frame 0, (0, 1) would still touch.
    const std::vector<Pair> both{{0, 1}, {0, 2}}, left{{0, 2}};
    ASSERT_EQ(off.frames, (std::vector<std::vector<Pair>>{both, left, left}));
    EXPECT_EQ(on.frames, off.frames);
    ASSERT_EQ(on.stats[1].candidates, 2u);  // the padded boxes still overlap
    EXPECT_EQ(on.stats[0].static_pairs, 0u);
    EXPECT_EQ(on.stats[1].static_pairs, 1u) << "only (0, 2): object 1 moved";
    EXPECT_EQ(on.stats[2].static_pairs, 2u) << "nothing moved since frame 1";
  }
}

TEST(StaticPairs, PoseBitsNotValues) {
  const Pose p = make_similarity_pose(Mat3<double>::identity(), 1.0, {1, 0, 0});
  Pose q = p;
  EXPECT_TRUE(same_pose_bits(p, q));
  q.affine.translation.y = -0.0;  // equal to 0, but other bits
  EXPECT_FALSE(same_pose_bits(p, q));
  q = p;
  q.affine.linear.row[2].z = std::nextafter(1.0, 0.0);
  EXPECT_FALSE(same_pose_bits(p, q));
  q = p;
  q.stretch = std::nextafter(p.stretch, 2.0);
  EXPECT_FALSE(same_pose_bits(p, q));
  q = p;
  q.similarity = false;
  EXPECT_FALSE(same_pose_bits(p, q));
}

}  // namespace
}  // namespace collide
