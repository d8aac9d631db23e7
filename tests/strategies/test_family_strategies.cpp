// Every CPU strategy against the reference on one small scene of every generated family: sizes over
// decades, a terrain far larger than the objects on it, a pile whose contacts persist, clusters,
// big interlocked meshes, and fast motion.
#include <gtest/gtest.h>

#include <algorithm>

#include "family_scenes.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

struct Combination {
  std::string broad, narrow;
  TriTest test;
  BoundsKind bounds;
};

// As test_strategies.cpp's: every CPU pair but the peers' narrow phases, which hold to the
// reference only away from their tolerances (test_peers.cpp).
std::vector<Combination> cpu_combinations() {
  std::vector<Combination> out;
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies()) {
      if (b.device != Device::Cpu || n.device != Device::Cpu || n.peer) continue;
      if (b.peer) {
        out.push_back({b.name, n.name, TriTest::Sat, BoundsKind::Cube});
        continue;
      }
      for (TriTest t : {TriTest::Sat, TriTest::Moller})
        for (BoundsKind k : {BoundsKind::Cube, BoundsKind::Tight}) out.push_back({b.name, n.name, t, k});
    }
  return out;
}

TEST(Families, EveryCpuCombinationEqualsTheReferenceOnEveryFamily) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, scene] : test::family_scenes(seed, 5)) {
    SCOPED_TRACE(name);
    const Replay replay = test::record(scene);
    const RunResult reference = run_replay(replay, test::reference_config());
    std::size_t hits = 0;
    for (const auto& frame : reference.frames) hits += frame.size();
    EXPECT_GT(hits, 0u) << "a scene without contact proves little";
    for (const Combination& c : cpu_combinations()) {
      const RunResult run = run_replay(replay, test::config(c.broad, c.narrow, Precision::Double, c.test, c.bounds));
      for (std::size_t f = 0; f < run.frames.size(); ++f)
        ASSERT_EQ(run.frames[f], reference.frames[f]) << c.broad << " x " << c.narrow << " frame " << f;
    }
    // Broad phases that are not peers find brute force's candidates exactly, pair for pair.
    for (const auto& b : broad_strategies()) {
      if (b.device != Device::Cpu || b.peer) continue;
      auto brute = find_broad(kReferenceBroad).make(StrategyOptions{});
      auto broad = b.make(StrategyOptions{});
      brute->prepare(replay.geometry);
      broad->prepare(replay.geometry);
      std::vector<Pair> expected, got;
      for (std::size_t f = 0; f < replay.frame_count(); ++f) {
        brute->find_pairs(replay.frame(f), expected);
        broad->find_pairs(replay.frame(f), got);
        std::sort(expected.begin(), expected.end());
        std::sort(got.begin(), got.end());
        ASSERT_EQ(got, expected) << b.name << " frame " << f;
      }
    }
  }
}

}  // namespace
}  // namespace collide
