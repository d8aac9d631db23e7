#include <algorithm>
#include <cub/block/block_reduce.cuh>

#include "device_memory.cuh"
#include "frame_extent.cuh"

namespace collide::gpu {
namespace {

constexpr int kReduceBlock = 256;

// Doubles as unsigned integers of the same order, so that atomicMax reduces them exactly.
__device__ __forceinline__ unsigned long long ordered(double d) {
  const auto u = static_cast<unsigned long long>(__double_as_longlong(d));
  return (u >> 63) ? ~u : (u | 0x8000000000000000ull);
}

struct Larger {  // cub::Max went away in CCCL 3; this works with every version
  __device__ unsigned long long operator()(unsigned long long a, unsigned long long b) const { return a > b ? a : b; }
};

__global__ void reduce_extent(const Aabb* boxes, uint32_t n, ReducedExtent* out) {
  unsigned long long maxima[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
  double sums[6] = {0, 0, 0, 0, 0, 0};
  for (uint32_t i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += gridDim.x * blockDim.x) {
    const Aabb b = boxes[i];
    for (int k = 0; k < 3; ++k) {
      maxima[k] = max(maxima[k], ~ordered(b.lo[k]));
      maxima[3 + k] = max(maxima[3 + k], ordered(b.hi[k]));
      maxima[6 + k] = max(maxima[6 + k], ordered(b.hi[k] - b.lo[k]));
      const double centre = 0.5 * (b.lo[k] + b.hi[k]);
      sums[k] += centre;
      sums[3 + k] += centre * centre;
    }
  }
  using MaxReduce = cub::BlockReduce<unsigned long long, kReduceBlock>;
  using SumReduce = cub::BlockReduce<double, kReduceBlock>;
  __shared__ union {
    typename MaxReduce::TempStorage max;
    typename SumReduce::TempStorage sum;
  } temp;
  unsigned long long* max_out = &out->not_lo[0];  // not_lo, hi, extent: nine in a row
  for (int k = 0; k < 9; ++k) {
    const unsigned long long m = MaxReduce(temp.max).Reduce(maxima[k], Larger());
    __syncthreads();  // the temp storage is reused by the next reduction
    if (threadIdx.x == 0) atomicMax(&max_out[k], m);
  }
  double* sum_out = &out->sum[0];  // sum, sum_sq: six in a row
  for (int k = 0; k < 6; ++k) {
    const double s = SumReduce(temp.sum).Sum(sums[k]);
    __syncthreads();
    if (threadIdx.x == 0) atomicAdd(&sum_out[k], s);
  }
}

}  // namespace

void reduce_frame_extent(const Aabb* boxes, uint32_t n, ReducedExtent* out, cudaStream_t stream, LaunchTally& tally) {
  COLLIDE_CUDA_CHECK(cudaMemsetAsync(out, 0, sizeof(ReducedExtent), stream));
  const uint32_t blocks = std::min<uint32_t>((n + kReduceBlock - 1) / kReduceBlock, 1024);
  reduce_extent<<<blocks, kReduceBlock, 0, stream>>>(boxes, n, out);
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add(2);
}

}  // namespace collide::gpu
