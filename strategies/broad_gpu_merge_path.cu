// broad `gpu-merge-path`: bottom-up merge sort where each thread writes a fixed number of outputs,
// starting where the merge path crosses its first output (found by binary search), so every level
// keeps every thread busy however few and long the runs become.
#include "gpu/gpu_broad_phase.cuh"
#include "gpu/merge_levels.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

constexpr uint32_t kOutputsPerThread = 8;  // enough sequential work to pay for the search

class GpuMergePath final : public gpu::SortedSweep {
 public:
  using SortedSweep::SortedSweep;

 protected:
  void sort(const Aabb* boxes, uint32_t n) override {
    keys_in_object_order(boxes, n);
    const int block = options_.block_size;
    for (uint32_t width = 1; width < n; width *= 2) {
      const uint64_t pair_span = 2ull * width, pairs = (uint64_t(n) + pair_span - 1) / pair_span;
      const uint64_t threads = pairs * ((pair_span + kOutputsPerThread - 1) / kOutputsPerThread);
      const auto blocks = uint32_t((threads + block - 1) / block);
      gpu::merge_level<<<blocks, block, 0, stream_>>>(keys_.data(), ids_.data(), n, width, kOutputsPerThread,
                                                      keys_alt_.data(), ids_alt_.data());
      COLLIDE_CUDA_CHECK_LAUNCH();
      keys_.swap(keys_alt_);
      ids_.swap(ids_alt_);
    }
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options) {
  gpu::require_device("gpu-merge-path");
  return std::make_unique<GpuMergePath>(options);
}

}  // namespace collide
