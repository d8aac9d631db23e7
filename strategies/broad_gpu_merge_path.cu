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
    gpu::merge_sort(keys_, ids_, keys_alt_, ids_alt_, n, kOutputsPerThread, options_.block_size, stream_,
                    tally_);
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options) {
  gpu::require_device("gpu-merge-path");
  return std::make_unique<GpuMergePath>(options);
}

}  // namespace collide
