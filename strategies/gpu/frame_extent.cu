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

__global__ void reduce_extent(const Aabb* boxes, uint32_t n, ReducedExtent* out, CellPlan* plan, int fixed_axis) {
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
  if (!plan) return;
  __shared__ bool last;
  if (threadIdx.x == 0) {
    __threadfence();  // this block's atomics are seen before its count
    last = atomicAdd(&out->blocks_done, 1u) == gridDim.x - 1;
  }
  __syncthreads();
  if (!last || threadIdx.x != 0) return;
  __threadfence();
  // Read past L1, where the other blocks' atomics are not.
  ReducedExtent whole;
  for (int k = 0; k < 3; ++k) {
    whole.not_lo[k] = __ldcg(&out->not_lo[k]);
    whole.hi[k] = __ldcg(&out->hi[k]);
    whole.extent[k] = __ldcg(&out->extent[k]);
    whole.sum[k] = __ldcg(&out->sum[k]);
    whole.sum_sq[k] = __ldcg(&out->sum_sq[k]);
  }
  *plan = plan_cells(decode(whole), n, fixed_axis);
}

}  // namespace

void reduce_frame_extent(const Aabb* boxes, uint32_t n, ReducedExtent* out, cudaStream_t stream, LaunchTally& tally,
                         CellPlan* plan, int fixed_axis) {
  COLLIDE_CUDA_CHECK(cudaMemsetAsync(out, 0, sizeof(ReducedExtent), stream));
  const uint32_t blocks = std::max<uint32_t>(std::min<uint32_t>((n + kReduceBlock - 1) / kReduceBlock, 1024), 1);
  reduce_extent<<<blocks, kReduceBlock, 0, stream>>>(boxes, n, out, plan, fixed_axis);
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add(2);
}

}  // namespace collide::gpu
