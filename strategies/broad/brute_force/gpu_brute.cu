// broad `gpu-brute`: every pair of boxes on the device, each block staging tiles of boxes in shared
// memory: the device reference and the contender for small N.
#include <algorithm>

#include "strategies/broad/gpu_broad_phase.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;

// Block (x, y) tests the boxes of row block y against the tile of column block x: a 2-D grid, so
// that even a few thousand objects fill the device (one block per row left most SMs idle). Tiles
// wholly before their row block hold no pair (i < j) and return at once.
__global__ void all_pairs(const Aabb* boxes, uint32_t n, uint32_t row_blocks, PairSink sink) {
  extern __shared__ Aabb tile[];
  const uint32_t base = blockIdx.x * blockDim.x;
  for (uint32_t row = blockIdx.y; row < row_blocks; row += gridDim.y) {
    const uint32_t first = row * blockDim.x;
    if (base + blockDim.x <= first + 1) continue;  // every j of the tile <= every i of the row
    __syncthreads();                               // the previous row's reads of the tile are done
    if (base + threadIdx.x < n) tile[threadIdx.x] = boxes[base + threadIdx.x];
    __syncthreads();
    const uint32_t i = first + threadIdx.x;
    if (i >= n) continue;
    const Aabb mine = boxes[i];
    const uint32_t count = min(blockDim.x, n - base);
    for (uint32_t t = 0; t < count; ++t)
      if (base + t > i && overlaps(mine, tile[t])) sink.push({i, base + t});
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
    const uint32_t block = uint32_t(options_.block_size), blocks = gpu::blocks_for(n, block);
    const dim3 grid(blocks, std::min<uint32_t>(blocks, 65535));  // rows beyond the limit loop
    all_pairs<<<grid, block, block * sizeof(Aabb), stream_>>>(boxes, n, blocks, sink);
    COLLIDE_CUDA_CHECK_LAUNCH();
    tally_.add();
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_brute(const StrategyOptions& options, const OptionValues&) {
  gpu::require_device("gpu-brute");
  return std::make_unique<GpuBrute>(options, /*sweep_axis=*/-1);
}

}  // namespace collide
