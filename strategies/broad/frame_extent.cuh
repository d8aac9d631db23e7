#pragma once
// The frame's extent (collide/bounds.hpp FrameExtent) reduced on the device: smallest minima,
// largest maxima and box sizes exactly, through doubles mapped to integers of the same order and
// integer atomics, and the centre sums that pick the sweep axis. It is folded in by the kernel
// that computes the boxes (DeviceScene), so that no pass reads them again; sweeps read it, or the
// cell sweep's plan that the last block to fold makes of it, from device memory.
#include <bit>
#include <cstdint>

#include "collide/bounds.hpp"
#include "strategies/broad/cell_sweep/cell_sweep.hpp"

namespace collide::gpu {

/// All zero is the starting value of every field: maxima of ordered values (minima kept as maxima
/// of their complements) and sums.
struct ReducedExtent {
  unsigned long long not_lo[3], hi[3], extent[3];
  /// The same minima and maxima of the boxes the previous frame's plan keeps in its grid (where
  /// sizes are counted): this frame's grid spans those, where it leaves the same boxes out.
  unsigned long long kept_not_lo[3], kept_hi[3];
  double sum[3], sum_sq[3];
  unsigned size_bins[cells::kSizeBins];  ///< boxes of each size class, where the plan leaves large ones out
  unsigned blocks_done;                  ///< the blocks that have folded theirs in: the last one knows the whole
};

/// Where a frame's extent goes: `extent` (null: the frame needs none), and with `plan`, the cell
/// sweep's plan of the extent (`fixed_axis` as plan_cells takes it), made once by the last block
/// rather than by every thread of the later kernels (a chain of double divisions a thread). With a plan, the extent is
/// read by nothing but the plan's making, so the last block zeroes it for the next frame once the plan is written: the
/// frame then takes no memset node (the caller zeroes it once, before the first frame). Without one, later kernels read
/// the extent, and the caller zeroes it each frame.
///
/// With `key_plan` too (and a plan), the box kernel also writes each object's sweep key and index
/// (`keys`, `ids`: the sort's input), keyed by the plan the previous frame made, which key_plan
/// holds (zeroed before the first frame: no plan yet, no keys). The last block then leaves in
/// `plan` the plan those keys were made with, with this frame's reach, where they still serve this
/// frame (keys_still_serve: the same boxes left out, the rest fitting its columns), and otherwise this frame's own plan
/// with `rekey` set, for a kernel to make the keys again; and this frame's plan in key_plan, for the next frame. The
/// keys then take no pass of their own over the boxes in frames whose boxes fit the last frame's grid: all of them in a
/// scene whose boxes keep their size.
///
/// With `large_apart`, the box kernels also count the boxes of each size class (`size_bins`), and a
/// plan leaves the few largest out of the grid (cell_sweep.hpp's large_boxes, under `large`).
struct ExtentTarget {
  ReducedExtent* extent = nullptr;
  CellPlan* plan = nullptr;
  int fixed_axis = -1;
  CellPlan* key_plan = nullptr;
  uint32_t* keys = nullptr;
  uint32_t* ids = nullptr;
  bool large_apart = false;
  LargeBoxPolicy large{};
  /// Whether the box kernels count size classes (SizeCount) for this target.
  __host__ __device__ bool counts_sizes() const { return large_apart; }
};

/// A block's count of its boxes' size classes, in shared memory: each warp's lanes of one class
/// add once. Zeroed by the block before its first box (then a barrier), folded by fold_extent.
struct SizeCount {
  unsigned* bins;  // cells::kSizeBins, shared
  __device__ void zero() const {
    for (uint32_t b = threadIdx.x; b < uint32_t(cells::kSizeBins); b += blockDim.x) bins[b] = 0;
  }
  __device__ void add(const Aabb& box) const {
    const int bin = cells::size_bin(box);
    const unsigned peers = __match_any_sync(__activemask(), bin);
    if (__ffs(peers) - 1 == int(threadIdx.x & 31)) atomicAdd(&bins[bin], unsigned(__popc(peers)));
  }
};

/// The box kernels' share of keying (ExtentTarget::key_plan): object i's key by `previous` (the
/// block's copy of the key plan), and its index, unless there is no previous plan (x_bits 0: the
/// frame is keyed again after the boxes).
__device__ __forceinline__ void write_key(const ExtentTarget& target, const CellPlan& previous, uint32_t i,
                                          const Aabb& box) {
  if (previous.x_bits == 0) return;
  target.keys[i] = cell_sweep_key(previous, box);
  target.ids[i] = i;
}

/// The double of an ordered integer (ordered's inverse); on the host too, where a test reads a
/// folded extent back.
__host__ __device__ __forceinline__ double unordered(unsigned long long e) {
  const unsigned long long bits = (e >> 63) ? (e & 0x7fffffffffffffffull) : ~e;
#ifdef __CUDA_ARCH__
  return __longlong_as_double(static_cast<long long>(bits));
#else
  return std::bit_cast<double>(bits);
#endif
}

// Doubles as unsigned integers of the same order, so that atomicMax reduces them exactly.
__device__ __forceinline__ unsigned long long ordered(double d) {
  const auto u = static_cast<unsigned long long>(__double_as_longlong(d));
  return (u >> 63) ? ~u : (u | 0x8000000000000000ull);
}

__device__ inline FrameExtent decode(const ReducedExtent& r) {
  FrameExtent e;
  for (int k = 0; k < 3; ++k) {
    e.lo[k] = unordered(~r.not_lo[k]);
    e.hi[k] = unordered(r.hi[k]);
    e.extent[k] = unordered(r.extent[k]);
    e.sum[k] = r.sum[k];
    e.sum_sq[k] = r.sum_sq[k];
  }
  return e;
}

/// The sweep axis: fixed, or the largest spread of this frame's box centres.
__device__ __forceinline__ int sweep_axis(const ReducedExtent& r, uint32_t n, int fixed) {
  return fixed >= 0 ? fixed : axis_of_largest_spread(r.sum, r.sum_sq, double(n > 0 ? n : 1));
}

/// One thread's share of the extent: the boxes it computed.
struct ExtentShare {
  static constexpr int kMaxima = 15;
  unsigned long long maxima[kMaxima] = {};  // not_lo, hi, extent, kept_not_lo, kept_hi
  double sums[6] = {0, 0, 0, 0, 0, 0};      // sum, sum_sq
  /// `kept`: the box stays in the grid of the plan its frame is keyed by.
  __device__ void add(const Aabb& b, bool kept = false) {
    for (int k = 0; k < 3; ++k) {
      const unsigned long long not_lo = ~ordered(b.lo[k]), hi = ordered(b.hi[k]);
      maxima[k] = max(maxima[k], not_lo);
      maxima[3 + k] = max(maxima[3 + k], hi);
      maxima[6 + k] = max(maxima[6 + k], ordered(b.hi[k] - b.lo[k]));
      if (kept) {
        maxima[9 + k] = max(maxima[9 + k], not_lo);
        maxima[12 + k] = max(maxima[12 + k], hi);
      }
      const double centre = 0.5 * (b.lo[k] + b.hi[k]);
      sums[k] += centre;
      sums[3 + k] += centre * centre;
    }
  }
  /// The whole warp's share, in lane 0 (every lane of a full warp calls it).
  __device__ void fold_warp() {
    for (int d = 16; d > 0; d /= 2) {
      for (int k = 0; k < kMaxima; ++k) maxima[k] = max(maxima[k], __shfl_down_sync(0xffffffffu, maxima[k], d));
      for (int k = 0; k < 6; ++k) sums[k] += __shfl_down_sync(0xffffffffu, sums[k], d);
    }
  }
};

/// Folds every thread's share into target.extent (zeroed before the kernel): across each warp by
/// shuffles, the warps' shares across the block by the first warp's shuffles, then one atomic a
/// value a block. Every thread of every block calls it once (blocks of whole warps, at most 32);
/// with target.plan, the last block writes the plan of the n boxes, then zeroes the extent (no
/// other block touches it by then: each counted itself done after its last atomic). The block's
/// fold takes no shared-memory atomics (lane 0 of each warp took its turn at 15 of them, 64-bit
/// maxima and double sums), and the block's own sums come in a fixed order.
/// `sizes` (where target.counts_sizes()): the block's size classes, folded in as well.
__device__ inline void fold_extent(ExtentShare share, const ExtentTarget& target, uint32_t n, SizeCount sizes = {}) {
  __shared__ unsigned long long warp_maxima[32][ExtentShare::kMaxima];
  __shared__ double warp_sums[32][6];
  const uint32_t warp = threadIdx.x / 32, lane = threadIdx.x & 31;
  share.fold_warp();
  if (lane == 0) {
    for (int k = 0; k < ExtentShare::kMaxima; ++k) warp_maxima[warp][k] = share.maxima[k];
    for (int k = 0; k < 6; ++k) warp_sums[warp][k] = share.sums[k];
  }
  __syncthreads();
  if (warp != 0) return;
  ReducedExtent* out = target.extent;
  if (target.counts_sizes()) {
    for (uint32_t b = lane; b < uint32_t(cells::kSizeBins); b += 32)
      if (sizes.bins[b]) atomicAdd(&out->size_bins[b], sizes.bins[b]);
    __threadfence();  // seen before lane 0 counts the block done (the warp's barrier orders the lanes)
    __syncwarp();
  }
  ExtentShare block_share;
  if (lane < blockDim.x / 32) {
    for (int k = 0; k < ExtentShare::kMaxima; ++k) block_share.maxima[k] = warp_maxima[lane][k];
    for (int k = 0; k < 6; ++k) block_share.sums[k] = warp_sums[lane][k];
  }
  block_share.fold_warp();
  if (lane != 0) return;
  unsigned long long* max_out = &out->not_lo[0];  // not_lo, hi, extent, kept_not_lo, kept_hi: in a row
  static_assert(offsetof(ReducedExtent, kept_hi) == 12 * sizeof(unsigned long long));
  const int maxima = target.counts_sizes() ? ExtentShare::kMaxima : 9;
  double* sum_out = &out->sum[0];  // sum, sum_sq: six in a row
  for (int k = 0; k < maxima; ++k) atomicMax(&max_out[k], block_share.maxima[k]);
  for (int k = 0; k < 6; ++k) atomicAdd(&sum_out[k], block_share.sums[k]);
  if (!target.plan) return;
  __threadfence();  // this block's atomics are seen before its count
  if (atomicAdd(&out->blocks_done, 1u) != gridDim.x - 1) return;
  __threadfence();
  // The last block: read past L1, where the other blocks' atomics are not.
  ReducedExtent whole;
  for (int k = 0; k < 3; ++k) {
    whole.not_lo[k] = __ldcg(&out->not_lo[k]);
    whole.hi[k] = __ldcg(&out->hi[k]);
    whole.extent[k] = __ldcg(&out->extent[k]);
    whole.sum[k] = __ldcg(&out->sum[k]);
    whole.sum_sq[k] = __ldcg(&out->sum_sq[k]);
  }
  const FrameExtent e = decode(whole);
  LargeBoxes large;
  if (target.counts_sizes()) {
    uint32_t bins[cells::kSizeBins];
    for (int b = 0; b < cells::kSizeBins; ++b) bins[b] = __ldcg(&out->size_bins[b]);
    large = large_boxes(bins, n, e, target.large);
  }
  // Every block read the previous plan before counting itself done: it may be replaced.
  CellPlan previous{};
  if (target.key_plan) previous = *target.key_plan;
  // The grid spans the boxes it keeps where they are known: those the previous plan kept, where
  // this frame leaves the same classes out (else it spans every box, which is exact but wider).
  FrameExtent spanned = e;
  if (large.count && previous.x_bits != 0 && previous.large_count && previous.large_from_bin == large.from_bin)
    for (int k = 0; k < 3; ++k) {
      spanned.lo[k] = unordered(~__ldcg(&out->kept_not_lo[k]));
      spanned.hi[k] = unordered(__ldcg(&out->kept_hi[k]));
    }
  const CellPlan made = plan_cells(spanned, n, target.fixed_axis, large);
  const FrameExtent grid = grid_extent(spanned, large);
  CellPlan swept = made;
  swept.rekey = 1;
  if (target.key_plan) {
    if (previous.x_bits != 0 && keys_still_serve(previous, made, grid)) {
      swept = previous;
      swept.reach = grid.extent[previous.axis];
      swept.large_count = made.large_count;
      swept.rekey = 0;
    }
    *target.key_plan = made;
  }
  *target.plan = swept;
  *out = ReducedExtent{};
}

}  // namespace collide::gpu
