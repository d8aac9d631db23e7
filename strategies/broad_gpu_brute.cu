// broad `gpu-brute`: every pair of boxes on the device, each block staging tiles of boxes in shared
// memory: the device reference and the contender for small N.
#include "gpu/gpu_broad_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;

__global__ void all_pairs(const Aabb* boxes, uint32_t n, PairSink sink) {
  extern __shared__ Aabb tile[];
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  const Aabb mine = boxes[min(i, n - 1)];
  // Tiles wholly before this block's first object hold no pair (i < j) of it.
  for (uint32_t base = blockIdx.x * blockDim.x; base < n; base += blockDim.x) {
    if (base + threadIdx.x < n) tile[threadIdx.x] = boxes[base + threadIdx.x];
    __syncthreads();
    const uint32_t count = min(blockDim.x, n - base);
    if (i < n)
      for (uint32_t t = 0; t < count; ++t)
        if (base + t > i && overlaps(mine, tile[t])) sink.push({i, base + t});
    __syncthreads();
  }
}

class GpuBrute final : public gpu::GpuBroadPhase {
 public:
  using GpuBroadPhase::GpuBroadPhase;

 protected:
  void restart(uint32_t) override {}
  void order(const Aabb*, uint32_t) override {}
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n == 0) return;
    const int block = options_.block_size;
    all_pairs<<<(n + block - 1) / block, block, block * sizeof(Aabb), stream_>>>(boxes, n, sink);
    COLLIDE_CUDA_CHECK_LAUNCH();
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_brute(const StrategyOptions& options) {
  gpu::require_device("gpu-brute");
  return std::make_unique<GpuBrute>(options);
}

}  // namespace collide
