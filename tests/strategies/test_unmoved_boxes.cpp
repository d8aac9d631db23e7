// --static in the CPU box broad phases: an object whose pose is bit-identical to last frame's keeps
// its box. The boxes are a fresh build's bit for bit, an object moved by the fewest ulps that move its box gets a new
// one, and every CPU broad phase finds the same candidates with it as without.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "collide/unmoved.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

// A box broad phase that only looks at its boxes.
class BoxesSeen final : public BoxBroadPhase {
 public:
  using BoxBroadPhase::BoxBroadPhase;
  using BoxBroadPhase::kept_boxes;
  std::vector<Aabb> boxes;

 protected:
  void restart(std::size_t) override {}
  void pairs_from_boxes(std::span<const Aabb> b, std::vector<Pair>&) override { boxes.assign(b.begin(), b.end()); }
};

bool same_bits(const std::vector<Aabb>& a, const std::vector<Aabb>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Aabb)) == 0;
}

std::size_t unmoved_count(const Replay& replay, std::size_t f) {
  std::size_t count = 0;
  for (std::size_t i = 0; f > 0 && i < replay.geometry.object_count(); ++i)
    count += same_pose_bits(replay.frame(f - 1)[i], replay.frame(f)[i]);
  return count;
}

// A random scene's mostly frozen run, then its last frame again with one frozen object moved along
// x by the fewest ulps of its position that move its box in both kinds (one ulp may round away in
// the box's sum): the one farthest along x.
Replay frozen_then_one_ulp(uint64_t seed, std::size_t& nudged) {
  Replay r = test::mostly_frozen(test::record(test::random_scene(seed, 60, 3, 2.0)));
  const auto last = r.frame(r.frame_count() - 1);
  std::vector<Pose> moved(last.begin(), last.end());
  nudged = 1;
  for (std::size_t i = 1; i < moved.size(); ++i)
    if (i % 3 != 0 && std::abs(moved[i].affine.translation.x) > std::abs(moved[nudged].affine.translation.x))
      nudged = i;
  const BoxBuilder cube(r.geometry, BoundsKind::Cube), tight(r.geometry, BoundsKind::Tight);
  const auto box_moved = [&](const BoxBuilder& b) {
    const Aabb before = b.box_of(nudged, last[nudged]), after = b.box_of(nudged, moved[nudged]);
    return std::memcmp(&before, &after, sizeof(Aabb)) != 0;
  };
  double& x = moved[nudged].affine.translation.x;
  for (int ulps = 0; ulps < 64 && (ulps == 0 || !box_moved(cube) || !box_moved(tight)); ++ulps)
    x = std::nextafter(x, HUGE_VAL);
  r.poses.insert(r.poses.end(), moved.begin(), moved.end());
  return r;
}

TEST(UnmovedBoxes, KeptBoxesAreAFreshBuildsBitForBit) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::size_t nudged = 0;
  const Replay replay = frozen_then_one_ulp(seed, nudged);
  const std::size_t last = replay.frame_count() - 1;
  for (BoundsKind kind : {BoundsKind::Cube, BoundsKind::Tight}) {
    SCOPED_TRACE(kind == BoundsKind::Cube ? "cube" : "tight");
    BoxesSeen on(kind, true), off(kind, false);
    on.prepare(replay.geometry);
    off.prepare(replay.geometry);
    std::vector<Pair> pairs;
    std::vector<Aabb> before_last;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      if (f == last) before_last = off.boxes;
      on.find_pairs(replay.frame(f), pairs);
      off.find_pairs(replay.frame(f), pairs);
      EXPECT_TRUE(same_bits(on.boxes, off.boxes)) << "frame " << f;
      EXPECT_EQ(on.kept_boxes(), unmoved_count(replay, f)) << "frame " << f;
      EXPECT_EQ(off.kept_boxes(), 0u);
    }
    EXPECT_GT(unmoved_count(replay, 1), 0u);
    // The ulps moved the nudged object's box: one kept by an approximate comparison would be stale.
    EXPECT_EQ(on.kept_boxes(), replay.geometry.object_count() - 1);
    EXPECT_NE(std::memcmp(&before_last[nudged], &off.boxes[nudged], sizeof(Aabb)), 0);
    // prepare() starts afresh: its first frame keeps nothing.
    on.prepare(replay.geometry);
    on.find_pairs(replay.frame(last), pairs);
    EXPECT_EQ(on.kept_boxes(), 0u);
  }
}

TEST(UnmovedBoxes, EveryCpuBroadPhaseFindsTheSameCandidatesWithAndWithout) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::size_t nudged = 0;
  const Replay replay = frozen_then_one_ulp(seed, nudged);
  for (const auto& b : broad_strategies()) {
    if (b.device != Device::Cpu) continue;
    for (BoundsKind kind : {BoundsKind::Cube, BoundsKind::Tight}) {
      SCOPED_TRACE(b.name + (kind == BoundsKind::Cube ? " cube" : " tight"));
      StrategyOptions options;
      options.bounds = kind;
      auto on = b.make(options);
      options.keep_unmoved = false;
      auto off = b.make(options);
      on->prepare(replay.geometry);
      off->prepare(replay.geometry);
      std::vector<Pair> with, without;
      for (std::size_t f = 0; f < replay.frame_count(); ++f) {
        on->find_pairs(replay.frame(f), with);
        off->find_pairs(replay.frame(f), without);
        std::sort(with.begin(), with.end());
        std::sort(without.begin(), without.end());
        ASSERT_EQ(with, without) << "frame " << f;
      }
      EXPECT_FALSE(with.empty());
    }
  }
}

}  // namespace
}  // namespace collide
