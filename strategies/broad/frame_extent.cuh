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
  double sum[3], sum_sq[3];
  unsigned blocks_done;  ///< the blocks that have folded theirs in: the last one knows the whole
};

/// Where a frame's extent goes: `extent` (null: the frame needs none), and with `plan`, the cell
/// sweep's plan of the whole extent (`fixed_axis` as plan_cells takes it), made once by the last
/// block; every thread of the later kernels working it out again cost tens of microseconds a
/// kernel at 1M objects (a chain of double divisions a thread). With a plan, the extent is read
/// by nothing but the plan's making, so the last block zeroes it for the next frame once the
/// plan is written: the frame then takes no memset node (the caller zeroes it once, before the
/// first frame). Without one, later kernels read the extent, and the caller zeroes it each frame.
///
/// With `key_plan` too (and a plan), the box kernel also writes each object's sweep key and index
/// (`keys`, `ids`: the sort's input), keyed by the plan the previous frame made, which key_plan
/// holds (zeroed before the first frame: no plan yet, no keys). The last block then leaves in
/// `plan` the plan those keys were made with, with this frame's reach, where this frame's boxes
/// fit it (plan_fits), and otherwise this frame's own plan with `rekey` set, for a kernel to make
/// the keys again; and this frame's plan in key_plan, for the next frame. The keys then take no
/// pass of their own over the boxes in frames whose boxes fit the last frame's grid: all of them
/// in a scene whose boxes keep their size.
struct ExtentTarget {
  ReducedExtent* extent = nullptr;
  CellPlan* plan = nullptr;
  int fixed_axis = -1;
  CellPlan* key_plan = nullptr;
  uint32_t* keys = nullptr;
  uint32_t* ids = nullptr;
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
  unsigned long long maxima[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // not_lo, hi, extent
  double sums[6] = {0, 0, 0, 0, 0, 0};                         // sum, sum_sq
  __device__ void add(const Aabb& b) {
    for (int k = 0; k < 3; ++k) {
      maxima[k] = max(maxima[k], ~ordered(b.lo[k]));
      maxima[3 + k] = max(maxima[3 + k], ordered(b.hi[k]));
      maxima[6 + k] = max(maxima[6 + k], ordered(b.hi[k] - b.lo[k]));
      const double centre = 0.5 * (b.lo[k] + b.hi[k]);
      sums[k] += centre;
      sums[3 + k] += centre * centre;
    }
  }
  /// The whole warp's share, in lane 0 (every lane of a full warp calls it).
  __device__ void fold_warp() {
    for (int d = 16; d > 0; d /= 2) {
      for (int k = 0; k < 9; ++k) maxima[k] = max(maxima[k], __shfl_down_sync(0xffffffffu, maxima[k], d));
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
__device__ inline void fold_extent(ExtentShare share, const ExtentTarget& target, uint32_t n) {
  __shared__ unsigned long long warp_maxima[32][9];
  __shared__ double warp_sums[32][6];
  const uint32_t warp = threadIdx.x / 32, lane = threadIdx.x & 31;
  share.fold_warp();
  if (lane == 0) {
    for (int k = 0; k < 9; ++k) warp_maxima[warp][k] = share.maxima[k];
    for (int k = 0; k < 6; ++k) warp_sums[warp][k] = share.sums[k];
  }
  __syncthreads();
  if (warp != 0) return;
  ExtentShare block_share;
  if (lane < blockDim.x / 32) {
    for (int k = 0; k < 9; ++k) block_share.maxima[k] = warp_maxima[lane][k];
    for (int k = 0; k < 6; ++k) block_share.sums[k] = warp_sums[lane][k];
  }
  block_share.fold_warp();
  if (lane != 0) return;
  ReducedExtent* out = target.extent;
  unsigned long long* max_out = &out->not_lo[0];  // not_lo, hi, extent: nine in a row
  double* sum_out = &out->sum[0];                 // sum, sum_sq: six in a row
  for (int k = 0; k < 9; ++k) atomicMax(&max_out[k], block_share.maxima[k]);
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
  const CellPlan made = plan_cells(e, n, target.fixed_axis);
  CellPlan swept = made;
  swept.rekey = 1;
  if (target.key_plan) {
    // Every block read the previous plan before counting itself done: it may be replaced.
    const CellPlan previous = *target.key_plan;
    if (previous.x_bits != 0 && plan_fits(previous, e)) {
      swept = previous;
      swept.reach = e.extent[previous.axis];
      swept.rekey = 0;
    }
    *target.key_plan = made;
  }
  *target.plan = swept;
  *out = ReducedExtent{};
}

}  // namespace collide::gpu
