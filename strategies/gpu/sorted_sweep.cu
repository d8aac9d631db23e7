#include <cub/block/block_reduce.cuh>

#include "collide/error.hpp"
#include "gpu_broad_phase.cuh"
#include "sweep_keys.cuh"

namespace collide::gpu {
namespace {

constexpr int kMomentBlock = 256;

// Sums of the box centres and of their squares per axis, for the axis of largest spread.
__global__ void centre_moments(const Aabb* boxes, uint32_t n, double* moments) {
  double local[6] = {0, 0, 0, 0, 0, 0};
  for (uint32_t i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += gridDim.x * blockDim.x)
    for (int k = 0; k < 3; ++k) {
      const double c = 0.5 * (boxes[i].lo[k] + boxes[i].hi[k]);
      local[k] += c;
      local[3 + k] += c * c;
    }
  using Reduce = cub::BlockReduce<double, kMomentBlock>;
  __shared__ typename Reduce::TempStorage temp;
  for (int k = 0; k < 6; ++k) {
    const double sum = Reduce(temp).Sum(local[k]);
    __syncthreads();  // the temp storage is reused by the next reduction
    if (threadIdx.x == 0) atomicAdd(&moments[k], sum);
  }
}

// The sweep axis: fixed, or the largest spread of this frame's box centres. Every thread works it
// out from the same six sums, which costs less than a kernel launch that would store it.
__device__ __forceinline__ int sweep_axis(const double* moments, uint32_t n, int fixed) {
  return fixed >= 0 ? fixed : axis_of_largest_spread(moments, moments + 3, double(n));
}

__global__ void object_order_keys(const Aabb* boxes, uint32_t n, const double* moments, int fixed, uint32_t* keys,
                                  uint32_t* ids) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) {
    keys[i] = sweep_key(boxes[i].lo[sweep_axis(moments, n, fixed)]);
    ids[i] = i;
  }
}

__global__ void previous_order_keys(const Aabb* boxes, uint32_t n, const double* moments, int fixed, const uint32_t* ids,
                                    uint32_t* keys) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) keys[k] = sweep_key(boxes[ids[k]].lo[sweep_axis(moments, n, fixed)]);
}

// One thread per sorted position scans forward while the next minimum is not beyond its maximum,
// with the full 3-D test; each pair is found once, by its earlier member in the sorted order.
__global__ void sweep(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes, uint32_t n, const double* moments,
                      int fixed, PairSink sink) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  const uint32_t a = ids[k];
  const Aabb box = boxes[a];
  const double hi = box.hi[sweep_axis(moments, n, fixed)];
  for (uint32_t m = k + 1; m < n && double(key_value(keys[m])) <= hi; ++m) {
    const uint32_t b = ids[m];
    if (overlaps(box, boxes[b])) sink.push(canonical_pair(a, b));
  }
}

}  // namespace

void SortedSweep::restart(uint32_t objects) {
  require_sweep_axis(options_);
  reserve_keys(objects);
  moments_.reserve(6);
}

void SortedSweep::order(const Aabb* boxes, uint32_t n) {
  if (n == 0) return;
  if (options_.sweep_axis < 0) {
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(moments_.data(), 0, 6 * sizeof(double), stream_));
    const uint32_t blocks = std::min<uint32_t>((n + kMomentBlock - 1) / kMomentBlock, 1024);
    centre_moments<<<blocks, kMomentBlock, 0, stream_>>>(boxes, n, moments_.data());
    COLLIDE_CUDA_CHECK_LAUNCH();
    tally_.add(2);
  }
  sort(boxes, n);
}

void SortedSweep::emit(const Aabb* boxes, uint32_t n, PairSink sink) {
  if (n == 0) return;
  const int block = options_.block_size;
  sweep<<<(n + block - 1) / block, block, 0, stream_>>>(keys_.data(), ids_.data(), boxes, n, moments_.data(),
                                                        options_.sweep_axis, sink);
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally_.add();
}

void SortedSweep::keys_in_object_order(const Aabb* boxes, uint32_t n) {
  const int block = options_.block_size;
  object_order_keys<<<(n + block - 1) / block, block, 0, stream_>>>(boxes, n, moments_.data(), options_.sweep_axis,
                                                                    keys_.data(), ids_.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally_.add();
}

void SortedSweep::keys_in_previous_order(const Aabb* boxes, uint32_t n) {
  const int block = options_.block_size;
  previous_order_keys<<<(n + block - 1) / block, block, 0, stream_>>>(boxes, n, moments_.data(), options_.sweep_axis,
                                                                      ids_.data(), keys_.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally_.add();
}

}  // namespace collide::gpu
