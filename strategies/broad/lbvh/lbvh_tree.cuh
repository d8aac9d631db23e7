#pragma once
// The linear BVH's shape, for host and device (COLLIDE_HD, so that the host can check it): Morton
// codes of box centres, Karras's internal nodes from the sorted codes (each one found from the codes
// alone, so one thread a node builds the whole tree), the escape links ("ropes") that let a walk go
// without a stack, and the walk itself.
//
// Layout: with n >= 2 leaves there are n - 1 internal nodes, node 0 the root; internal node i is
// node i and leaf k (sorted position k) is node n - 1 + k. Internal node i covers the leaves
// [first, last], one end of which is i, and splits them after leaf `split`.
#include <cmath>
#include <cstdint>

#include "collide/hd.hpp"

namespace collide::lbvh {

/// No node: where a walk ends.
inline constexpr uint32_t kNone = 0xffffffffu;
/// 21 bits an axis: 63 bits of code, so a million objects of mixed sizes rarely share one.
inline constexpr int kAxisBits = 21;
inline constexpr int kCodeBits = 3 * kAxisBits;
inline constexpr uint32_t kCells = 1u << kAxisBits;

/// The low 21 bits of x, two zero bits after each.
COLLIDE_HD_INLINE uint64_t spread_bits(uint64_t x) {
  x &= kCells - 1;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

COLLIDE_HD_INLINE uint64_t morton_code(uint32_t x, uint32_t y, uint32_t z) {
  return spread_bits(x) << 2 | spread_bits(y) << 1 | spread_bits(z);
}

/// The cell along one axis of a centre at `c`, the grid starting at `lo` with `scale` cells a unit:
/// clamped into the grid (a NaN, from a zero extent's infinite scale, goes to cell 0). The codes
/// only shape the tree: any cells give a correct one, good cells a shallow one.
COLLIDE_HD_INLINE uint32_t grid_cell(double c, double lo, double scale) {
  const double q = fmin(fmax((c - lo) * scale, 0.0), double(kCells - 1));
  return uint32_t(q);
}

/// Cells a unit along an axis the frame's boxes span from lo to hi (0 where they span nothing).
COLLIDE_HD_INLINE double grid_scale(double lo, double hi) {
  const double span = hi - lo;
  return span > 0 ? double(kCells) / span : 0.0;
}

COLLIDE_HD_INLINE int leading_zeros(uint64_t x) {
#if defined(__CUDA_ARCH__)
  return __clzll(static_cast<long long>(x));
#else
  return x ? __builtin_clzll(x) : 64;
#endif
}

COLLIDE_HD_INLINE int leading_zeros(uint32_t x) {
#if defined(__CUDA_ARCH__)
  return __clz(static_cast<int>(x));
#else
  return x ? __builtin_clz(x) : 32;
#endif
}

/// Karras's delta: the length of the common prefix of the keys at sorted positions i and j, each key
/// the code followed by its position (96 bits, all distinct, increasing with the position: equal
/// codes are told apart by their positions, which keeps the tree binary and well formed); -1 for a j
/// outside [0, n). Codes use 63 bits, so codes that differ share fewer than 64 and equal ones more.
COLLIDE_HD_INLINE int common_prefix(const uint64_t* codes, int64_t n, int64_t i, int64_t j) {
  if (j < 0 || j >= n) return -1;
  const uint64_t a = codes[i], b = codes[j];
  if (a != b) return leading_zeros(a ^ b);
  return 64 + leading_zeros(uint32_t(i) ^ uint32_t(j));
}

/// Node index of leaf k among n leaves.
COLLIDE_HD_INLINE uint32_t leaf_node(uint32_t n, uint32_t k) { return n - 1 + k; }

struct InternalNode {
  uint32_t first, last;  ///< the leaves it covers
  uint32_t split;        ///< its left child covers [first, split], its right one [split + 1, last]
  uint32_t left, right;  ///< node indices
};

/// Internal node i (0 <= i < n - 1) of the tree over n >= 2 sorted codes (Karras 2012, figure 4):
/// the direction its range grows from i (towards the neighbour it shares more with), the range's
/// other end by an exponential then a binary search for the farthest key sharing more than i shares
/// with its other neighbour, then the split by a binary search for the last key sharing more than
/// the whole range does. Each internal node has one split, each split one node (the lowest common
/// ancestor of leaves split and split + 1), and the prefix grows strictly from a node to its
/// children, so no path holds more than 95 internal nodes.
COLLIDE_HD_INLINE InternalNode internal_node(const uint64_t* codes, uint32_t leaves, uint32_t node) {
  const int64_t n = leaves, i = node;
  // The two neighbours never share the same length with i (the keys are distinct and sorted).
  const int64_t d = common_prefix(codes, n, i, i + 1) > common_prefix(codes, n, i, i - 1) ? 1 : -1;
  const int shared_min = common_prefix(codes, n, i, i - d);
  int64_t most = 2;
  while (common_prefix(codes, n, i, i + most * d) > shared_min) most *= 2;
  int64_t length = 0;
  for (int64_t t = most / 2; t >= 1; t /= 2)
    if (common_prefix(codes, n, i, i + (length + t) * d) > shared_min) length += t;
  const int64_t j = i + length * d;
  const int shared = common_prefix(codes, n, i, j);
  // Steps of ceil(length / 2), ceil(length / 4), ..., 1: keys past j share at most `shared` with i.
  int64_t s = 0;
  for (int64_t t = length; t > 1;) {
    t = (t + 1) / 2;
    if (common_prefix(codes, n, i, i + (s + t) * d) > shared) s += t;
  }
  const int64_t split = i + s * d + (d < 0 ? -1 : 0);
  InternalNode out;
  out.first = uint32_t(d > 0 ? i : j);
  out.last = uint32_t(d > 0 ? j : i);
  out.split = uint32_t(split);
  out.left = out.first == out.split ? leaf_node(leaves, out.split) : out.split;
  out.right = out.last == out.split + 1 ? leaf_node(leaves, out.split + 1) : out.split + 1;
  return out;
}

/// Where a walk goes after the subtree of a node whose leaves end at `last`: the right child of the
/// node that splits after `last` (after_split[last]; the subtree is the right spine of that node's
/// left child), or nowhere after the last leaf. A walk then needs no stack (a node's rope is the
/// next node in depth-first order that is not in its subtree), whatever the tree's depth.
COLLIDE_HD_INLINE uint32_t rope(uint32_t last, uint32_t n, const uint32_t* after_split) {
  return last + 1 == n ? kNone : after_split[last];
}

/// The stackless walk from `node` in depth-first order, left child first: into a node whose box
/// `overlaps`, past one whose box does not; `leaf(node, record)` for every overlapping leaf (nodes
/// from `first_leaf` on are leaves). `load(node)` gives what the walk reads of a node: `link` (an
/// internal node's left child; a leaf's object), `rope`, and whatever `overlaps` reads. From leaf k's rope it meets
/// exactly the leaves after k in sorted order (the subtrees after leaf k's, none of them an ancestor of k), each at
/// most once.
template <class Load, class Overlaps, class Leaf>
COLLIDE_HD_INLINE void walk(uint32_t node, uint32_t first_leaf, Load&& load, Overlaps&& overlaps, Leaf&& leaf) {
  while (node != kNone) {
    const auto r = load(node);
    if (!overlaps(r)) {
      node = r.rope;
    } else if (node >= first_leaf) {
      leaf(node, r);
      node = r.rope;
    } else {
      node = r.link;
    }
  }
}

}  // namespace collide::lbvh
