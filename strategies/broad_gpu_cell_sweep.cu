// broad `gpu-cell-sweep`: sort and sweep inside the columns of a grid across the sweep axis
// (collide/cell_sweep.hpp, the same code as the CPU's cell-sweep). A frame: one reduction of the
// boxes' extent, one key per object, CUB's radix sort, then one thread per sorted object meeting
// its own column and four neighbouring ones: O(N) box tests where the plain sweep does O(N^5/3).
#include <cub/block/block_reduce.cuh>

#include "collide/cell_sweep.hpp"
#include "collide/error.hpp"
#include "gpu/gpu_broad_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;

constexpr int kReduceBlock = 256;

// Doubles as unsigned integers of the same order, so that atomicMax reduces them exactly.
__device__ __forceinline__ unsigned long long ordered(double d) {
  const auto u = static_cast<unsigned long long>(__double_as_longlong(d));
  return (u >> 63) ? ~u : (u | 0x8000000000000000ull);
}
__device__ __forceinline__ double unordered(unsigned long long e) {
  return __longlong_as_double(static_cast<long long>((e >> 63) ? (e & 0x7fffffffffffffffull) : ~e));
}

// All zero is the starting value of every field: maxima of ordered values (minima kept as maxima
// of their complements) and sums.
struct ReducedExtent {
  unsigned long long not_lo[3], hi[3], extent[3];
  double sum[3], sum_sq[3];
};

__device__ FrameExtent decode(const ReducedExtent& r) {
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

// Every thread works the plan out from the same reduced extent: cheaper than a launch to store it.
__global__ void cell_keys(const Aabb* boxes, uint32_t n, const ReducedExtent* extent, int fixed_axis, uint32_t* keys,
                          uint32_t* ids) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const CellPlan plan = plan_cells(decode(*extent), n, fixed_axis);
  keys[i] = cell_sweep_key(plan, boxes[i]);
  ids[i] = i;
}

struct PushTo {
  PairSink sink;
  __device__ void operator()(Pair p) const { sink.push(p); }
};

__global__ void cell_sweep(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes, uint32_t n,
                           const ReducedExtent* extent, int fixed_axis, PairSink sink) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  const CellPlan plan = plan_cells(decode(*extent), n, fixed_axis);
  cell_sweep_from(k, keys, ids, boxes, n, plan, PushTo{sink});
}

class GpuCellSweep final : public gpu::KeySortPhase {
 public:
  using KeySortPhase::KeySortPhase;

 protected:
  void restart(uint32_t objects) override {
    require_sweep_axis(options_);
    reserve_keys(objects);
    extent_.reserve(1);
  }
  void order(const Aabb* boxes, uint32_t n) override {
    if (n == 0) return;
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(extent_.data(), 0, sizeof(ReducedExtent), stream_));
    const uint32_t reduce_blocks = std::min<uint32_t>((n + kReduceBlock - 1) / kReduceBlock, 1024);
    reduce_extent<<<reduce_blocks, kReduceBlock, 0, stream_>>>(boxes, n, extent_.data());
    COLLIDE_CUDA_CHECK_LAUNCH();
    const int block = options_.block_size;
    cell_keys<<<(n + block - 1) / block, block, 0, stream_>>>(boxes, n, extent_.data(), options_.sweep_axis,
                                                              keys_.data(), ids_.data());
    COLLIDE_CUDA_CHECK_LAUNCH();
    tally_.add(3);
    radix_sort(n);
  }
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n == 0) return;
    const int block = options_.block_size;
    cell_sweep<<<(n + block - 1) / block, block, 0, stream_>>>(keys_.data(), ids_.data(), boxes, n, extent_.data(),
                                                               options_.sweep_axis, sink);
    COLLIDE_CUDA_CHECK_LAUNCH();
    tally_.add();
  }

 private:
  gpu::DeviceBuffer<ReducedExtent> extent_;
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options) {
  gpu::require_device("gpu-cell-sweep");
  return std::make_unique<GpuCellSweep>(options);
}

}  // namespace collide
