#pragma once
// The frame's extent (collide/bounds.hpp FrameExtent) reduced on the device: smallest minima,
// largest maxima and box sizes exactly, through doubles mapped to integers of the same order and
// integer atomics, and the centre sums that pick the sweep axis. It is folded in by the kernel
// that computes the boxes (DeviceScene), so that no pass reads them again; sweeps read it, or the
// cell sweep's plan that the last block to fold makes of it, from device memory.
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/cell_sweep.hpp"

namespace collide::gpu {

/// A block's share of the extent goes to one of kExtentSlots slots (blockIdx.x modulo), each on
/// its own cache lines: a million objects in 256-thread blocks are 4,096 blocks of 16 atomics, and
/// on one line they wait for each other (cube_boxes took 113 us at 1M objects on an H100 and on an
/// H200 alike, 1.6 TB/s of either's 3.4 and 4.8).
inline constexpr unsigned kExtentSlots = 64;
struct alignas(128) ExtentSlot {
  unsigned long long maxima[9];  ///< not_lo, hi, extent
  double sums[6];                ///< sum, sum_sq
};

/// All zero is the starting value of every field: maxima of ordered values (minima kept as maxima
/// of their complements) and sums. The whole frame's fields are written once, by the last block
/// to fold (the slots folded together); the later kernels read them.
struct ReducedExtent {
  unsigned long long not_lo[3], hi[3], extent[3];
  double sum[3], sum_sq[3];
  unsigned blocks_done;  ///< the blocks that have folded theirs in: the last one knows the whole
  ExtentSlot slots[kExtentSlots];
};

/// Where a frame's extent goes: `extent` (null: the frame needs none), and with `plan`, the cell
/// sweep's plan of the whole extent (`fixed_axis` as plan_cells takes it), made once by the last
/// block; every thread of the later kernels working it out again cost tens of microseconds a
/// kernel at 1M objects (a chain of double divisions a thread).
struct ExtentTarget {
  ReducedExtent* extent = nullptr;
  CellPlan* plan = nullptr;
  int fixed_axis = -1;
};

__device__ __forceinline__ double unordered(unsigned long long e) {
  return __longlong_as_double(static_cast<long long>((e >> 63) ? (e & 0x7fffffffffffffffull) : ~e));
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
  __device__ void add(const ExtentSlot& slot) {  // read past L1, where the blocks' atomics are not
    for (int k = 0; k < 9; ++k) maxima[k] = max(maxima[k], __ldcg(&slot.maxima[k]));
    for (int k = 0; k < 6; ++k) sums[k] += __ldcg(&slot.sums[k]);
  }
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
};

/// Folds the block's shares into block_maxima and block_sums (shared, zeroed before a
/// __syncthreads): across each warp by shuffles, then an atomic a value a warp. Every thread of the
/// block calls it (blocks of whole warps).
__device__ inline void fold_block(ExtentShare share, unsigned long long* block_maxima, double* block_sums) {
  for (int d = 16; d > 0; d /= 2) {
    for (int k = 0; k < 9; ++k) share.maxima[k] = max(share.maxima[k], __shfl_down_sync(0xffffffffu, share.maxima[k], d));
    for (int k = 0; k < 6; ++k) share.sums[k] += __shfl_down_sync(0xffffffffu, share.sums[k], d);
  }
  if ((threadIdx.x & 31) == 0) {
    for (int k = 0; k < 9; ++k) atomicMax(&block_maxima[k], share.maxima[k]);
    for (int k = 0; k < 6; ++k) atomicAdd(&block_sums[k], share.sums[k]);
  }
}

/// Folds every thread's share into target.extent (zeroed before the kernel): across the block
/// (fold_block), one atomic a value a block into the block's slot; the last block to fold then
/// folds the slots the same way and writes the whole frame's fields, and with target.plan the plan
/// of the n boxes. Every thread of every block calls it once (blocks of whole warps).
__device__ inline void fold_extent(ExtentShare share, const ExtentTarget& target, uint32_t n) {
  __shared__ unsigned long long block_maxima[9];
  __shared__ double block_sums[6];
  __shared__ bool last;
  if (threadIdx.x < 9) block_maxima[threadIdx.x] = 0;
  if (threadIdx.x < 6) block_sums[threadIdx.x] = 0;
  __syncthreads();
  fold_block(share, block_maxima, block_sums);
  __syncthreads();
  ReducedExtent* out = target.extent;
  if (threadIdx.x == 0) {
    ExtentSlot& slot = out->slots[blockIdx.x % kExtentSlots];
    for (int k = 0; k < 9; ++k) atomicMax(&slot.maxima[k], block_maxima[k]);
    for (int k = 0; k < 6; ++k) atomicAdd(&slot.sums[k], block_sums[k]);
    __threadfence();  // this block's atomics are seen before its count
    last = atomicAdd(&out->blocks_done, 1u) == gridDim.x - 1;
  }
  __syncthreads();  // thread 0 has read the block's fold; `last` is set
  if (!last) return;
  __threadfence();
  ExtentShare slots;
  for (unsigned s = threadIdx.x; s < kExtentSlots; s += blockDim.x) slots.add(out->slots[s]);
  if (threadIdx.x < 9) block_maxima[threadIdx.x] = 0;
  if (threadIdx.x < 6) block_sums[threadIdx.x] = 0;
  __syncthreads();
  fold_block(slots, block_maxima, block_sums);
  __syncthreads();
  if (threadIdx.x != 0) return;
  for (int k = 0; k < 3; ++k) {
    out->not_lo[k] = block_maxima[k];
    out->hi[k] = block_maxima[3 + k];
    out->extent[k] = block_maxima[6 + k];
    out->sum[k] = block_sums[k];
    out->sum_sq[k] = block_sums[3 + k];
  }
  if (target.plan) *target.plan = plan_cells(decode(*out), n, target.fixed_axis);
}

}  // namespace collide::gpu
