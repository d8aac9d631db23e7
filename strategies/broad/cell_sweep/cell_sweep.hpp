#pragma once
// Sweep and prune inside the columns of a grid. A 1-D sweep at fixed density tests about N^(2/3)
// neighbours per object (every box whose extent along the sweep axis overlaps), so a million
// objects cost billions of box tests. Cutting space across the sweep axis into columns at least
// as wide as the largest box the grid keeps (the few largest are tested apart: large_boxes) keeps
// that to a handful: each object is sorted once, by the key
// (its home column, its minimum along the sweep axis), and meets only its own column and four
// neighbouring ones. One sort of N keys of at most 32 bits, as in the plain sweep, and O(N) box tests.
//
// Host and device run this same code: the CPU strategy `cell-sweep` and the GPU strategy
// `gpu-cell-sweep` differ only in how they reduce, sort and loop.
#include <cfloat>
#include <cstddef>
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/hd.hpp"

namespace collide {

/// The grid of one frame: the sweep axis, the columns across it and the quantized sweep keys.
struct CellPlan {
  int axis, u, v;           ///< sweep axis and the two across it
  double origin[3];         ///< the frame's smallest minima
  double width[2];          ///< column width along u and v
  double inverse_cell[2];   ///< 1 / width
  int cells[2];             ///< columns along u and v
  uint32_t v_bits, x_bits;  ///< key layout: [u cell | v cell | quantized minimum]
  uint32_t column_bits;     ///< of the column part (u and v cells); keys lie below 2^(column_bits + x_bits)
  double x_scale;           ///< quantization of the sweep axis
  double reach;             ///< largest extent along the sweep axis of the boxes the grid keeps: how far before a
                            ///< box a neighbour may start
  uint32_t rekey;           ///< GPU only: the keys of the frame were not made with this plan (gpu-cell-sweep)
  /// The boxes the grid leaves out (LargeBoxes): those of size class large_from_bin or above, where
  /// large_count is not 0. They take the largest key and sort last.
  uint32_t large_count;
  int large_from_bin;
};

namespace cells {

/// A length widened by a margin far above the rounding of the formulas that compare with it: a
/// column's least width (cell_of), and how far back a sweep looks for neighbours (the plan's reach).
COLLIDE_HD_INLINE double widened(double length) { return length * (1 + 1e-6); }

/// The narrowest column for boxes as wide as `extent`: boxes that overlap have home columns at most
/// one apart.
COLLIDE_HD_INLINE double least_width(double extent) { return widened(extent); }

COLLIDE_HD_INLINE constexpr uint32_t bits_for(uint64_t count) {
  uint32_t bits = 0;
  while ((uint64_t(1) << bits) < count) ++bits;
  return bits;
}

/// Size classes: a box's class is the binary exponent of its largest side, offset so that sides
/// from 2^-32 to 2^31 each get their own (smaller and larger ones clamp to the ends).
inline constexpr int kSizeBins = 64;

COLLIDE_HD_INLINE int size_bin(const Aabb& b) {
  const double x = b.hi[0] - b.lo[0], y = b.hi[1] - b.lo[1], z = b.hi[2] - b.lo[2];
  const double side = x > y ? (x > z ? x : z) : (y > z ? y : z);
  if (!(side > 0)) return 0;                     // zero, or not a number
  if (!(side <= DBL_MAX)) return kSizeBins - 1;  // infinite: the largest class
  const int bin = ::ilogb(side) + kSizeBins / 2;
  return bin < 0 ? 0 : bin >= kSizeBins ? kSizeBins - 1 : bin;
}

/// Every box of a class below `bin` has sides shorter than this.
COLLIDE_HD_INLINE double bin_floor(int bin) { return ::ldexp(1.0, bin - kSizeBins / 2); }

/// Column index of a coordinate: monotone in x, so that boxes that overlap have home columns at
/// most one apart (a column is wider than any box, with margin for the rounding of this formula).
COLLIDE_HD_INLINE int cell_of(double x, double origin, double inverse, int cells) {
  const double t = (x - origin) * inverse;
  if (!(t > 0)) return 0;
  return t >= double(cells - 1) ? cells - 1 : int(t);
}

/// A coordinate along the sweep axis, given as its offset from the plan's origin, rounded down to
/// x_bits: monotone in the offset (sweeps that hold offsets rounded outward bound keys by it).
COLLIDE_HD_INLINE uint32_t quantize_offset(const CellPlan& p, double offset) {
  const double t = offset * p.x_scale;
  const double top = double((uint64_t(1) << p.x_bits) - 1);
  if (!(t > 0)) return 0;
  return t >= top ? uint32_t(top) : uint32_t(t);
}

/// Minimum along the sweep axis, rounded down to x_bits: monotone, so sorted keys keep the order
/// of the minima up to ties, and a key never exceeds the minimum it stands for.
COLLIDE_HD_INLINE uint32_t quantize(const CellPlan& p, double x) { return quantize_offset(p, x - p.origin[p.axis]); }

/// The largest key of a plan, which only the boxes the grid leaves out take (cell_sweep_key): the
/// sort puts them last, after every box of the grid.
COLLIDE_HD_INLINE uint32_t large_key(const CellPlan& p) {
  return uint32_t((uint64_t(1) << (p.column_bits + p.x_bits)) - 1);
}

/// A grid box's key, below large_key: the last column's highest level shares the level below it
/// (ties only lengthen the walks).
COLLIDE_HD_INLINE uint32_t key(const CellPlan& p, int cu, int cv, uint32_t quantized) {
  const uint64_t column = (uint64_t(cu) << p.v_bits) | uint64_t(cv);
  const uint32_t k = uint32_t((column << p.x_bits) | quantized), largest = large_key(p);
  return k < largest ? k : largest - 1;
}

/// The column part of a key: (u cell, v cell), below 2^16.
COLLIDE_HD_INLINE uint32_t column_of_key(const CellPlan& p, uint32_t key) {
  return uint32_t(uint64_t(key) >> p.x_bits);  // x_bits may be 32, where there is one column
}
COLLIDE_HD_INLINE uint32_t column_count(const CellPlan& p) { return 1u << p.column_bits; }

}  // namespace cells

namespace cells {

/// The bits of a plan's column index for n boxes: about 32 boxes a column, at most 2^16 columns
/// (so below n/16 columns, or one, and at most key_bits(n) - 4 bits). A plan has at most 2^column_bits(n) columns,
/// whatever the extent (plan_cells: each axis across gets at most 2^(its share of the bits) cells).
COLLIDE_HD_INLINE constexpr uint32_t column_bits(uint64_t n) {
  uint32_t bits = 0;
  while (bits < 16 && (uint64_t(32) << bits) < n) ++bits;
  return bits;
}

/// The bits of every key of a plan for n boxes, which the sort then covers (a radix sort's
/// passes go with its bits: CUB's single-tile sort of up to 4,864 keys takes 6 bits a pass, its
/// onesweep 8). The sweep axis gets what the columns leave, 2^(key_bits - column bits) levels a
/// column, so that n boxes in any number of columns have about 16 levels a box along it (ties
/// only lengthen the sweep's walks: a key never exceeds the minimum it stands for).
COLLIDE_HD_INLINE constexpr uint32_t key_bits(uint64_t n) {
  const uint32_t bits = bits_for(n) + 4;
  return bits < 32 ? bits : 32;
}

}  // namespace cells

/// First position of keys[0, n) not below `k`.
COLLIDE_HD_INLINE uint32_t lower_bound_key(const uint32_t* keys, uint32_t n, uint32_t k) {
  uint32_t lo = 0, hi = n;
  while (lo < hi) {
    const uint32_t mid = lo + (hi - lo) / 2;
    if (keys[mid] < k) lo = mid + 1;
    else hi = mid;
  }
  return lo;
}

/// Room for column_starts: the most columns a plan has (2^16), and one past the last.
inline constexpr uint32_t kColumnStartsSize = (1u << 16) + 1;

/// starts[c]: the first sorted position whose column is c or later (column_count gets n), found
/// by a binary search of the keys, so that no thread fills a run of empty columns on its own.
/// (Each position filling the empty columns before its own left the last one to fill the run after
/// the last used column alone: 4,736 stores at 1M objects of the narrow suite's Brownian scene.)
COLLIDE_HD_INLINE uint32_t column_start(uint32_t c, const uint32_t* keys, uint32_t n, const CellPlan& p) {
  if (c >= cells::column_count(p)) return n;
  return lower_bound_key(keys, n, uint32_t(uint64_t(c) << p.x_bits));  // below 2^32: c < column_count
}

/// The part of the column-start table that sorted position k fills: column k's start, and
/// position 0 also the entry past the last column. Every entry is written by exactly one
/// position, so all positions may run at once: a plan of n boxes has at most n columns
/// (cells::column_bits: at most n/16 columns, or one).
COLLIDE_HD_INLINE void mark_column_starts(uint32_t k, const uint32_t* keys, uint32_t n, const CellPlan& p,
                                          uint32_t* starts) {
  const uint32_t columns = cells::column_count(p);
  if (k < columns) starts[k] = column_start(k, keys, n, p);
  if (k == 0) starts[columns] = n;
}

/// The few largest boxes the grid leaves out, so that columns fit the rest: a container, a floor or
/// a terrain under many small objects would otherwise widen every column to its own size, and the
/// grid would collapse into one sweep. The classes from the top down while they hold at most
/// `most` boxes (and under a sixteenth of all), where that narrows the columns fourfold or more.
/// Each left-out box meets every other box by a direct test (large_box_pairs): n x count tests.
struct LargeBoxes {
  uint32_t count = 0;
  int from_bin = cells::kSizeBins;
  double grid_bound = 0;  ///< every other box's sides are shorter (where count is not 0)
};

/// gpu-cell-sweep's and cell-sweep's limit on the boxes left out (the direct tests' share).
struct LargeBoxPolicy {
  uint32_t most = 32;
  double least_narrowing = 4;  ///< the largest box's size over the rest's bound
};
/// The policy of every strategy that keeps large boxes apart (both cell sweeps, gpu-lbvh).
inline constexpr LargeBoxPolicy kLargeBoxPolicy{};

COLLIDE_HD_INLINE LargeBoxes large_boxes(const uint32_t* bins, uint32_t n, const FrameExtent& e,
                                         const LargeBoxPolicy& policy) {
  LargeBoxes l;
  uint32_t count = 0;
  int b = cells::kSizeBins - 1;
  for (; b > 0; --b) {
    if (!bins[b]) continue;
    if (count + bins[b] > policy.most || uint64_t(count + bins[b]) * 16 >= n) break;
    count += bins[b];
    l.from_bin = b;
  }
  if (count == 0 || b == 0) return {};  // none, or nothing smaller left for the grid
  const double largest = e.extent[0] > e.extent[1] ? (e.extent[0] > e.extent[2] ? e.extent[0] : e.extent[2])
                                                   : (e.extent[1] > e.extent[2] ? e.extent[1] : e.extent[2]);
  const double bound = cells::bin_floor(b + 1);  // b: the largest class the grid keeps
  if (!(largest >= policy.least_narrowing * bound)) return {};
  l.count = count;
  l.grid_bound = bound;
  return l;
}

/// The extent the grid is made for: the boxes it keeps, whose sides are below the bound.
COLLIDE_HD_INLINE FrameExtent grid_extent(FrameExtent e, const LargeBoxes& l) {
  if (l.count)
    for (int k = 0; k < 3; ++k) e.extent[k] = e.extent[k] < l.grid_bound ? e.extent[k] : l.grid_bound;
  return e;
}

/// The plan for n boxes of this extent; `fixed_axis` -1 picks the axis of largest spread.
/// With `large` (large_boxes), the grid is made for the boxes it keeps (grid_extent), and those it
/// leaves out take large_key.
COLLIDE_HD_INLINE CellPlan plan_cells(const FrameExtent& whole, uint32_t n, int fixed_axis,
                                      const LargeBoxes& large = {}) {
  const FrameExtent e = grid_extent(whole, large);
  CellPlan p{};
  p.large_count = large.count;
  p.large_from_bin = large.from_bin;
  p.axis = fixed_axis >= 0 ? fixed_axis : axis_of_largest_spread(e, n);
  p.u = (p.axis + 1) % 3;
  p.v = (p.axis + 2) % 3;
  for (int k = 0; k < 3; ++k) p.origin[k] = e.lo[k];
  const uint32_t bits = cells::column_bits(n);
  const uint32_t axis_bits[2] = {(bits + 1) / 2, bits / 2};
  const int across[2] = {p.u, p.v};
  for (int w = 0; w < 2; ++w) {
    const int a = across[w];
    const double span = e.hi[a] - e.lo[a];
    const int target = 1 << axis_bits[w];
    double width = span / double(target);
    const double at_least = cells::least_width(e.extent[a]);
    if (width < at_least) width = at_least;
    if (!(width > 0)) width = 1;
    const double fit = span / width;  // NaN where span and width are infinite: as many cells as allowed
    p.cells[w] = fit < double(target - 1) ? int(fit) + 1 : target;
    p.width[w] = width;
    p.inverse_cell[w] = 1 / width;
  }
  p.v_bits = cells::bits_for(uint32_t(p.cells[1]));
  p.column_bits = cells::bits_for(uint32_t(p.cells[0])) + p.v_bits;  // at most column_bits(n)
  p.x_bits = cells::key_bits(n) - p.column_bits;                     // 4 or more
  const double span_x = e.hi[p.axis] - e.lo[p.axis];
  p.x_scale = span_x > 0 ? double((uint64_t(1) << p.x_bits) - 1) / span_x : 0;
  p.reach = e.extent[p.axis];
  return p;
}

/// Whether the keys of a plan made for an earlier frame still sweep boxes of extent `e` exactly:
/// its columns are as much wider than every box as plan_cells makes them (or one across an axis).
/// Boxes past the plan's grid clamp into its edge columns and lowest or highest levels, which
/// keeps the keys monotone: only the walks lengthen. The sweep takes this frame's reach
/// (plan_cells's for `e`).
COLLIDE_HD_INLINE bool plan_fits(const CellPlan& p, const FrameExtent& e) {
  const int across[2] = {p.u, p.v};
  for (int w = 0; w < 2; ++w)
    if (p.cells[w] > 1 && !(cells::least_width(e.extent[across[w]]) <= p.width[w])) return false;
  return true;
}

/// Whether the keys made with `previous` serve a frame whose own plan is `made` and whose grid
/// extent is `grid` (grid_extent): the same classes left out, and the rest fit previous's grid.
/// Nor are its columns more than twice as wide as this frame's own: a grid made before the large
/// boxes were left out, or across a wider span, would otherwise sweep coarser columns for good.
COLLIDE_HD_INLINE bool keys_still_serve(const CellPlan& previous, const CellPlan& made, const FrameExtent& grid) {
  if ((previous.large_count != 0) != (made.large_count != 0)) return false;
  if (made.large_count && previous.large_from_bin != made.large_from_bin) return false;
  for (int w = 0; w < 2; ++w)
    if (made.cells[w] > 1 && !(previous.width[w] <= 2 * made.width[w])) return false;
  return plan_fits(previous, grid);
}

/// Whether the box left out of the grid (left_out: its class is large_from_bin or above).
COLLIDE_HD_INLINE bool left_out(const CellPlan& p, const Aabb& b) {
  return p.large_count && cells::size_bin(b) >= p.large_from_bin;
}

COLLIDE_HD_INLINE uint32_t cell_sweep_key(const CellPlan& p, const Aabb& b) {
  if (left_out(p, b)) return cells::large_key(p);
  return cells::key(p, cells::cell_of(b.lo[p.u], p.origin[p.u], p.inverse_cell[0], p.cells[0]),
                    cells::cell_of(b.lo[p.v], p.origin[p.v], p.inverse_cell[1], p.cells[1]),
                    cells::quantize(p, b.lo[p.axis]));
}

/// The columns an object's sweep visits: its own (0), then the four neighbouring columns that come
/// after its own in key order (the other four own their pairs with it).
constexpr int kSweepColumns = 5;

/// What the sweep of the box at sorted position `k` needs in each of its columns.
struct SweepOrigin {
  uint32_t k, a;  ///< the sorted position and the box
  Aabb box;
  int cu, cv;            ///< its column
  uint32_t first, last;  ///< the quantized span a neighbour's start may lie in
};

/// `sorted_boxes[k]` is the box at sorted position k (ids[k]'s): the sweep reads boxes in the order
/// it walks them, not scattered by object.
COLLIDE_HD_INLINE SweepOrigin sweep_origin(uint32_t k, const uint32_t* ids, const Aabb* sorted_boxes,
                                           const CellPlan& p) {
  SweepOrigin o;
  o.k = k;
  o.a = ids[k];
  o.box = sorted_boxes[k];
  o.cu = cells::cell_of(o.box.lo[p.u], p.origin[p.u], p.inverse_cell[0], p.cells[0]);
  o.cv = cells::cell_of(o.box.lo[p.v], p.origin[p.v], p.inverse_cell[1], p.cells[1]);
  o.last = cells::quantize(p, o.box.hi[p.axis]);
  // A neighbour overlapping this box starts at most `reach` before it; widened past the rounding
  // of the subtraction, so the bound stays below every such start.
  const double x = o.box.lo[p.axis];
  const double from = x - (cells::widened(p.reach) + 4 * DBL_EPSILON * (x < 0 ? -x : x));
  o.first = cells::quantize(p, from);
  return o;
}

/// Where the box `o` meets column `c` of kSweepColumns: its own column's later boxes (c = 0), or
/// neighbour c's; the boxes at sorted positions [begin, end) whose keys lie in [lowest, highest]
/// (empty: the neighbour lies outside the grid). Each of the box's pairs lies in exactly one of its
/// columns. A neighbour's span starts below `lowest` (a lower bound finds where it rises to it);
/// the own column's starts right after the box.
struct ColumnSpan {
  bool empty;
  uint32_t begin, end, lowest, highest;
};

/// `Origin`: SweepOrigin, or what else holds its k, cu, cv, first and last.
template <class Origin>
COLLIDE_HD_INLINE ColumnSpan column_span(const Origin& o, int c, const uint32_t* starts, uint32_t n,
                                         const CellPlan& p) {
  if (c == 0) return {false, o.k + 1, n, 0, cells::key(p, o.cu, o.cv, o.last)};
  // Neighbours (du, dv): (0, 1), (1, -1), (1, 0), (1, 1) for c = 1 to 4; worked out rather than
  // looked up, since a table indexed by c goes to a GPU thread's stack.
  const int nu = o.cu + (c > 1 ? 1 : 0), nv = o.cv + (c == 1 ? 1 : c - 3);
  if (nu >= p.cells[0] || nv < 0 || nv >= p.cells[1]) return {true, 0, 0, 0, 0};
  const uint32_t column = cells::column_of_key(p, cells::key(p, nu, nv, 0));
  return {false, starts[column], starts[column + 1], cells::key(p, nu, nv, o.first), cells::key(p, nu, nv, o.last)};
}

/// The pairs that the box `o` owns in column `c` (column_span). keys[] are sorted, ids[k] is the
/// object at position k and sorted_boxes[k] its box, and starts[] the column starts
/// (mark_column_starts).
#if defined(__CUDACC__)
#pragma nv_exec_check_disable  // Emit is device-only on the device (an atomic push), host-only on the host
#endif
template <class Emit>
COLLIDE_HD_INLINE void cell_sweep_column(const SweepOrigin& o, int c, const uint32_t* keys, const uint32_t* ids,
                                         const Aabb* sorted_boxes, const uint32_t* starts, uint32_t n,
                                         const CellPlan& p, Emit&& emit) {
  if (keys[o.k] == cells::large_key(p)) return;  // left out of the grid: large_box_pairs
  const ColumnSpan s = column_span(o, c, starts, n, p);
  if (s.empty) return;
  uint32_t m = s.begin + (c > 0 ? lower_bound_key(keys + s.begin, s.end - s.begin, s.lowest) : 0);
  for (; m < s.end && keys[m] <= s.highest; ++m)
    if (overlaps(o.box, sorted_boxes[m])) emit(canonical_pair(o.a, ids[m]));
}

/// The first sorted position that the box at position k meets directly: the boxes left out of the
/// grid sort last, at [n - large_count, n); every box meets those after it there, so that each pair
/// with a left-out box comes once.
COLLIDE_HD_INLINE uint32_t first_large_partner(uint32_t k, uint32_t n, const CellPlan& p) {
  const uint32_t from = n - p.large_count;
  return k + 1 > from ? k + 1 : from;
}

/// The pairs of the box at sorted position k with the boxes left out of the grid.
#if defined(__CUDACC__)
#pragma nv_exec_check_disable
#endif
template <class Emit>
COLLIDE_HD_INLINE void large_box_pairs(uint32_t k, const uint32_t* ids, const Aabb* sorted_boxes, uint32_t n,
                                       const CellPlan& p, Emit&& emit) {
  for (uint32_t m = first_large_partner(k, n, p); m < n; ++m)
    if (overlaps(sorted_boxes[k], sorted_boxes[m])) emit(canonical_pair(ids[k], ids[m]));
}

/// Every pair that the box at sorted position `k` owns: its columns in turn.
#if defined(__CUDACC__)
#pragma nv_exec_check_disable
#endif
template <class Emit>
COLLIDE_HD_INLINE void cell_sweep_from(uint32_t k, const uint32_t* keys, const uint32_t* ids, const Aabb* sorted_boxes,
                                       const uint32_t* starts, uint32_t n, const CellPlan& p, Emit&& emit) {
  const SweepOrigin o = sweep_origin(k, ids, sorted_boxes, p);
  for (int c = 0; c < kSweepColumns; ++c) cell_sweep_column(o, c, keys, ids, sorted_boxes, starts, n, p, emit);
  large_box_pairs(k, ids, sorted_boxes, n, p, emit);
}

}  // namespace collide
