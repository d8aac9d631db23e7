// The slab decomposition without MPI: quantile cuts balance the counts, and, played out rank by
// rank in one process (owned objects by box centre, ghosts wherever a box reaches, the pair rule),
// every overlapping pair of boxes is reported by exactly one rank, which holds both objects.
// tests/mpi_test.sh runs the real thing under mpirun.
#include <gtest/gtest.h>

#include <map>

#include "collide/random.hpp"
#include "distributed/slabs.hpp"
#include "test_support.hpp"

namespace collide::distributed {
namespace {

TEST(Slabs, QuantileCutsBalanceTheCounts) {
  std::vector<double> xs;
  for (int i = 0; i < 10000; ++i) xs.push_back(std::pow(uniform(7, uint64_t(i), 0), 3.0));  // skewed
  const Slabs slabs = Slabs::at_quantiles(regular_sample(xs, 256), 4);
  ASSERT_EQ(slabs.boundaries().size(), 3u);
  std::vector<std::size_t> counts(4);
  for (double x : xs) ++counts[std::size_t(slabs.of(x))];
  for (std::size_t c : counts) EXPECT_NEAR(double(c), 2500.0, 150.0);
  EXPECT_FALSE(needs_rebalance(counts, 0.1));
  EXPECT_TRUE(needs_rebalance(std::vector<std::size_t>{4000, 2000, 2000, 2000}, 0.1));
  EXPECT_EQ(Slabs(3).of(1e300), 0);  // no cuts yet: everything in slab 0
  EXPECT_EQ(slabs.of(-1e300), 0);
  EXPECT_EQ(slabs.of(1e300), 3);
}

TEST(Slabs, EveryOverlappingPairHasOneOwnerHoldingBoth) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  // Boxes of very different sizes, so that some reach across several slabs.
  std::vector<Aabb> boxes;
  for (uint64_t i = 0; i < 600; ++i) {
    const double half = 0.05 + (i % 50 == 0 ? 3.0 : 0.5 * uniform(seed, i, 0));
    const Vec3<double> c{20 * uniform(seed, i, 1), 5 * uniform(seed, i, 2), 5 * uniform(seed, i, 3)};
    boxes.push_back({c - Vec3<double>{half, half, half}, c + Vec3<double>{half, half, half}});
  }
  for (int ranks : {1, 2, 3, 4, 7}) {
    std::vector<double> centres;
    for (const Aabb& b : boxes) centres.push_back(position(b, 0));
    const Slabs slabs = Slabs::at_quantiles(regular_sample(centres, 64), ranks);
    std::vector<std::vector<uint32_t>> held(static_cast<std::size_t>(ranks));
    std::size_t ghosts = 0;
    for (uint32_t i = 0; i < boxes.size(); ++i) {
      const int owner = slabs.of(position(boxes[i], 0));
      const auto [first, last] = slabs.reach(boxes[i].lo.x, boxes[i].hi.x);
      EXPECT_LE(first, owner);
      EXPECT_GE(last, owner);
      for (int s = first; s <= last; ++s) held[std::size_t(s)].push_back(i);
      ghosts += std::size_t(last - first);
    }
    std::map<Pair, int> reported;
    for (int r = 0; r < ranks; ++r) {
      const auto& mine = held[std::size_t(r)];
      for (std::size_t a = 0; a < mine.size(); ++a)
        for (std::size_t b = a + 1; b < mine.size(); ++b)
          if (overlaps(boxes[mine[a]], boxes[mine[b]]) && pair_owner(slabs, boxes[mine[a]], boxes[mine[b]], 0) == r)
            ++reported[canonical_pair(mine[a], mine[b])];
    }
    std::size_t overlapping = 0;
    for (uint32_t i = 0; i < boxes.size(); ++i)
      for (uint32_t j = i + 1; j < boxes.size(); ++j)
        if (overlaps(boxes[i], boxes[j])) {
          ++overlapping;
          const Pair pair{i, j};
          EXPECT_EQ(reported[pair], 1) << ranks << " ranks, pair " << i << " " << j;
        }
    EXPECT_EQ(reported.size(), overlapping) << ranks << " ranks";
    if (ranks > 1) {
      EXPECT_GT(ghosts, 0u) << ranks << " ranks";
    }
  }
}

}  // namespace
}  // namespace collide::distributed
