// broad `gpu-merge-seed`: bottom-up merge sort as the seed did it: one thread merges a whole pair
// of runs, so the last levels run on a handful of threads (the last on one). Kept as the seed's
// figure of what merge sort costs when it is not partitioned.
#include "gpu/merge_levels.cuh"
#include "gpu_strategies.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_gpu_merge_seed(const StrategyOptions& options) {
  gpu::require_device("gpu-merge-seed");
  return std::make_unique<gpu::MergeSortSweep>(options, 0);  // chunk 0: a whole pair of runs a thread
}

}  // namespace collide
