// --threads: every CPU strategy that declares it gives, on any number of threads, what it gives on
// one: the same candidates in the same order, the same colliding pairs, the same counters. The
// scenes are large enough (thousands of objects) that every part of the work is split.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "collide/error.hpp"
#include "family_scenes.hpp"
#include "generators/families.hpp"
#include "pipeline/simulation.hpp"
#include "strategies/parallel.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

constexpr int kThreadCounts[] = {2, 3, 7};

bool declares_threads(const OptionSchema& schema) {
  return std::any_of(schema.begin(), schema.end(), [](const OptionSpec& s) { return s.name == threads_option().name; });
}

StrategyOptions on_threads(int threads, bool keep_unmoved = true) {
  StrategyOptions options;
  options.keep_unmoved = keep_unmoved;
  options.values[threads_option().name] = std::to_string(threads);
  return options;
}

// Scenes of 20,000 objects, a few frames each: every loop of the broad phases takes several
// threads (strategies/parallel.hpp: kLeastPerThread), and a terrain's box is left out of the grid.
std::vector<std::pair<std::string, Replay>> large_scenes(uint64_t seed) {
  std::vector<std::pair<std::string, Replay>> out;
  BrownianOptions brownian;
  brownian.objects = 20000;
  brownian.density = 0.15;
  brownian.seed = seed;
  brownian.frames = 3;
  out.emplace_back("brownian", record_motion(make_brownian(brownian)));
  MixedSizesOptions mixed;
  mixed.objects = 20000;
  mixed.density = 0.2;
  mixed.seed = seed;
  mixed.frames = 3;
  out.emplace_back("mixed-sizes", record_motion(make_mixed_sizes(mixed)));
  GroundOptions ground;  // half of it resting, fixed: --static keeps boxes and answers
  ground.objects = 20000;
  ground.terrain_triangles = 2000;
  ground.resting = 0.5;
  ground.resting_fixed = true;
  ground.gap = 0;
  ground.density = 0.1;
  ground.seed = seed;
  ground.frames = 3;
  out.emplace_back("ground", record_motion(make_ground(ground)));
  return out;
}

TEST(Threads, BroadPhasesGiveOneThreadsCandidatesInItsOrder) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, replay] : large_scenes(seed)) {
    SCOPED_TRACE(name);
    for (const auto& b : broad_strategies()) {
      if (b.device != Device::Cpu || !declares_threads(b.options)) continue;
      auto one = b.make(on_threads(1));
      one->prepare(replay.geometry);
      std::vector<std::unique_ptr<BroadPhase>> many;
      for (int t : kThreadCounts) {
        many.push_back(b.make(on_threads(t)));
        many.back()->prepare(replay.geometry);
      }
      std::vector<Pair> expected, got;
      std::size_t total = 0;
      for (std::size_t f = 0; f < replay.frame_count(); ++f) {
        one->find_pairs(replay.frame(f), expected);
        total += expected.size();
        for (std::size_t k = 0; k < many.size(); ++k) {
          many[k]->find_pairs(replay.frame(f), got);
          ASSERT_EQ(got, expected) << b.name << " on " << kThreadCounts[k] << " threads, frame " << f;
        }
      }
      EXPECT_GT(total, replay.frame_count() * 1000) << b.name << ": the scene must give many candidates";
    }
  }
}

// The narrow phases after cell-sweep (itself on one thread), and the whole pipeline, --static on
// and off: the colliding pairs and every counter of one thread.
void expect_narrow_phases_agree(const Replay& replay, Precision precision, const std::string& only = {}) {
  for (const auto& n : narrow_strategies()) {
    if (n.device != Device::Cpu || !declares_threads(n.options) || (!only.empty() && n.name != only)) continue;
    if (std::find(n.precisions.begin(), n.precisions.end(), precision) == n.precisions.end()) continue;
    for (bool keep : {true, false}) {
      const auto run_on = [&](int threads) {
        PipelineConfig c = test::config("cell-sweep", n.name, precision);
        c.options.keep_unmoved = keep;
        c.options.values[threads_option().name] = std::to_string(threads);
        return run_replay(replay, c);
      };
      const RunResult one = run_on(1);
      std::size_t hits = 0;
      for (const auto& frame : one.frames) hits += frame.size();
      EXPECT_GT(hits, 0u) << n.name << ": a scene without contact proves little";
      for (int t : kThreadCounts) {
        const RunResult many = run_on(t);
        ASSERT_EQ(many.frames, one.frames) << n.name << " on " << t << " threads, --static " << keep;
        EXPECT_EQ(many.counters.box_tests, one.counters.box_tests) << n.name << " on " << t;
        EXPECT_EQ(many.counters.triangle_tests, one.counters.triangle_tests) << n.name << " on " << t;
        EXPECT_EQ(many.counters.pairs_tested, one.counters.pairs_tested) << n.name << " on " << t;
        EXPECT_EQ(many.counters.max_pair_tests, one.counters.max_pair_tests) << n.name << " on " << t;
        EXPECT_EQ(many.counters.escalated_tests, one.counters.escalated_tests) << n.name << " on " << t;
        EXPECT_EQ(many.counters.refined_tests, one.counters.refined_tests) << n.name << " on " << t;
      }
    }
  }
}

TEST(Threads, NarrowPhasesGiveOneThreadsPairsAndCounters) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  // Thousands of candidates (the pipeline's sorts split too), half of the objects at rest on the
  // ground's terrain (--static's answers kept).
  BrownianOptions brownian;
  brownian.objects = 5000;
  brownian.density = 0.15;
  brownian.seed = seed;
  brownian.frames = 3;
  expect_narrow_phases_agree(record_motion(make_brownian(brownian)), Precision::Double);
  GroundOptions ground;
  ground.objects = 5000;
  ground.terrain_triangles = 2000;
  ground.resting = 0.5;
  ground.resting_fixed = true;
  ground.gap = 0;
  ground.density = 0.1;
  ground.seed = seed;
  ground.frames = 3;
  expect_narrow_phases_agree(record_motion(make_ground(ground)), Precision::Double, "obb-tree");
  // Every family at its small size (a few hundred candidates: the pairs still go to several
  // threads), and the filtered mode, whose counters count escalations.
  for (const auto& [name, scene] : test::family_scenes(seed, 3)) {
    SCOPED_TRACE(name);
    const Replay replay = test::record(scene);
    expect_narrow_phases_agree(replay, Precision::Double);
    expect_narrow_phases_agree(replay, Precision::Filtered, "obb-tree");
  }
}

TEST(Threads, SpheresAsSpheresOnAnyThreads) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  BrownianOptions spheres;
  spheres.objects = 4000;
  spheres.density = 0.2;
  spheres.seed = seed;
  spheres.frames = 3;
  spheres.analytic_spheres = true;
  expect_narrow_phases_agree(record_motion(make_brownian(spheres)), Precision::Double, "spheres");
}

// A pair that a thread cannot decide (obb-tree takes no sheared pose) fails the frame as on one
// thread: the error comes out of the threads, once.
TEST(Threads, AnErrorOnAThreadFailsTheFrame) {
  BrownianOptions brownian;
  brownian.objects = 5000;
  brownian.density = 0.15;
  brownian.frames = 1;
  Replay replay = record_motion(make_brownian(brownian));
  auto broad = find_broad("cell-sweep").make(on_threads(1));
  broad->prepare(replay.geometry);
  std::vector<Pair> candidates;
  broad->find_pairs(replay.frame(0), candidates);
  ASSERT_GT(candidates.size(), 64u * 7);
  replay.poses[candidates[candidates.size() / 2].j].similarity = false;  // the first frame's
  for (int t : {1, 7}) {
    auto narrow = find_narrow("obb-tree").make(on_threads(t));
    narrow->prepare(replay.geometry);
    std::vector<Pair> out;
    EXPECT_THROW(narrow->collide(replay.frame(0), candidates, out), UnsupportedError) << t << " threads";
  }
}

TEST(Threads, ParallelSortIsStdSort) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::mt19937_64 random(seed);
  // Few distinct keys (many equal ones, told apart by the id) and many; sizes around the parts.
  for (std::size_t n : {std::size_t(0), std::size_t(1), std::size_t(5000), std::size_t(100003)}) {
    for (uint32_t distinct : {3u, 1u << 30}) {
      std::vector<std::pair<uint32_t, uint32_t>> v(n);
      for (std::size_t i = 0; i < n; ++i) v[i] = {uint32_t(random() % distinct), uint32_t(i)};
      std::vector<std::pair<uint32_t, uint32_t>> expected = v;
      std::sort(expected.begin(), expected.end());
      for (int t : {1, 2, 3, 7, 16}) {
        std::vector<std::pair<uint32_t, uint32_t>> got = v, scratch;
        parallel::sort(got, scratch, t);
        ASSERT_EQ(got, expected) << n << " values, " << distinct << " keys, " << t << " threads";
      }
    }
  }
}

TEST(Threads, TheOptionIsDeclaredOnceAndResolvesZeroToTheHardware) {
  EXPECT_EQ(threads_option().default_value, "0");
  EXPECT_GE(hardware_threads(), 1);
  const OptionValues all(OptionSchema{threads_option()}, {}, "test");
  EXPECT_EQ(threads_of(all), hardware_threads());
  const OptionValues three(OptionSchema{threads_option()}, {{"threads", "3"}}, "test");
  EXPECT_EQ(threads_of(three), 3);
  EXPECT_THROW(OptionValues(OptionSchema{threads_option()}, {{"threads", "-1"}}, "test"), UnsupportedError);
  // The peers and the GPU strategies do not declare it: the pair's threads are the one phase's that does.
  const GivenOptions four = {{"threads", "4"}};
  EXPECT_EQ(pair_threads(find_broad("linked-list"), &find_narrow("obb-tree"), four), 4);
  EXPECT_EQ(pair_threads(find_broad("cell-sweep"), nullptr, four), 4);
  EXPECT_EQ(pair_threads(find_broad("linked-list"), nullptr, four), 1);
  for (const auto& b : broad_strategies())
    if (b.peer) {
      EXPECT_EQ(pair_threads(b, nullptr, four), 1) << b.name;
    }
}

}  // namespace
}  // namespace collide
