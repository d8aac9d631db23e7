#pragma once
// The frame's extent (collide/bounds.hpp FrameExtent) reduced on the device: smallest minima,
// largest maxima and box sizes exactly, through doubles mapped to integers of the same order and
// integer atomics, and the centre sums that pick the sweep axis. Sweeps read it from device memory.
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/cell_sweep.hpp"
#include "frame_graph.cuh"

namespace collide::gpu {

/// All zero is the starting value of every field: maxima of ordered values (minima kept as maxima
/// of their complements) and sums.
struct ReducedExtent {
  unsigned long long not_lo[3], hi[3], extent[3];
  double sum[3], sum_sq[3];
  unsigned blocks_done;  ///< the blocks that have added theirs: the last one knows the whole
};

__device__ __forceinline__ double unordered(unsigned long long e) {
  return __longlong_as_double(static_cast<long long>((e >> 63) ? (e & 0x7fffffffffffffffull) : ~e));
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

/// Queues the reduction of boxes[0, n) into *out (a reset and one kernel). With `plan`, the last
/// block to finish also writes the cell sweep's plan of the whole extent there (`fixed_axis` as
/// plan_cells takes it): made once, where every thread of the later kernels working it out again
/// cost tens of microseconds a kernel at 1M objects (a chain of double divisions a thread).
void reduce_frame_extent(const Aabb* boxes, uint32_t n, ReducedExtent* out, cudaStream_t stream, LaunchTally& tally,
                         CellPlan* plan = nullptr, int fixed_axis = -1);

}  // namespace collide::gpu
