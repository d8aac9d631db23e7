#pragma once
// The decomposition of a scene over ranks, without the messaging: space cut into slabs along one
// axis at object-count quantiles, objects owned by the slab of their box's centre and copied as
// ghosts to every other slab their box reaches, and the one rule that gives each overlapping pair
// of boxes to exactly one rank.
#include <cstddef>
#include <span>
#include <utility>
#include <vector>

#include "collide/bounds.hpp"

namespace collide::distributed {

/// Slab s is [boundary s-1, boundary s) along the axis; the first starts at -inf, the last ends at +inf.
class Slabs {
 public:
  /// `count` slabs; with no boundaries yet, everything lies in slab 0.
  explicit Slabs(int count = 1) : count_(count) {}
  /// Boundaries at the count-quantiles of `sample` (any order); equal values share a slab.
  static Slabs at_quantiles(std::vector<double> sample, int count);

  int count() const { return count_; }
  const std::vector<double>& boundaries() const { return boundaries_; }
  /// The slab holding x.
  int of(double x) const;
  /// The first and last slab the closed interval [lo, hi] reaches.
  std::pair<int, int> reach(double lo, double hi) const { return {of(lo), of(hi)}; }

 private:
  int count_;
  std::vector<double> boundaries_;  // count - 1 of them, ascending, once set
};

/// Where an object lives along the axis: its box's centre.
inline double position(const Aabb& box, int axis) { return 0.5 * (box.lo[axis] + box.hi[axis]); }

/// The one slab that reports the pair of overlapping boxes a and b: the one holding the start of
/// their overlap along the axis. Both boxes reach it (the start lies inside both), so both objects
/// are there, owned or as ghosts.
inline int pair_owner(const Slabs& slabs, const Aabb& a, const Aabb& b, int axis) {
  return slabs.of(a.lo[axis] > b.lo[axis] ? a.lo[axis] : b.lo[axis]);
}

/// Whether the ranks' object counts drifted apart: the largest beyond (1 + tolerance) times the mean.
bool needs_rebalance(std::span<const std::size_t> counts, double tolerance);

/// Up to `k` values evenly spaced through the sorted `values` (the regular sample a rank
/// contributes to the global quantiles).
std::vector<double> regular_sample(std::vector<double> values, std::size_t k);

}  // namespace collide::distributed
