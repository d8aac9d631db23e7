// broad `gpu-merge-seed`: bottom-up merge sort as the seed did it: one thread merges a whole pair
// of runs, so the last levels run on a handful of threads (the last on one). Kept as the seed's
// figure of what merge sort costs when it is not partitioned.
#include "gpu/gpu_broad_phase.cuh"
#include "gpu/merge_levels.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

class GpuMergeSeed final : public gpu::SortedSweep {
 public:
  using SortedSweep::SortedSweep;

 protected:
  void sort(const Aabb* boxes, uint32_t n) override {
    keys_in_object_order(boxes, n);
    const int block = options_.block_size;
    for (uint32_t width = 1; width < n; width *= 2) {
      const uint64_t pairs = (uint64_t(n) + 2ull * width - 1) / (2ull * width);
      const auto blocks = uint32_t((pairs + block - 1) / block);
      gpu::merge_level<<<blocks, block, 0, stream_>>>(keys_.data(), ids_.data(), n, width, 0, keys_alt_.data(), ids_alt_.data());
      COLLIDE_CUDA_CHECK_LAUNCH();
      keys_.swap(keys_alt_);
      ids_.swap(ids_alt_);
    }
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_merge_seed(const StrategyOptions& options) {
  gpu::require_device("gpu-merge-seed");
  return std::make_unique<GpuMergeSeed>(options);
}

}  // namespace collide
