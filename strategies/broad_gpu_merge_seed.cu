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
    gpu::merge_sort(keys_, ids_, keys_alt_, ids_alt_, n, 0, options_.block_size, stream_,
                    tally_);
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_merge_seed(const StrategyOptions& options) {
  gpu::require_device("gpu-merge-seed");
  return std::make_unique<GpuMergeSeed>(options);
}

}  // namespace collide
