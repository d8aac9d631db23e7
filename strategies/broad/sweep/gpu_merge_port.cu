// broad `gpu-merge-port`: bottom-up merge sort as the earlier CUDA port did it: one thread merges a whole pair
// of runs, so the last levels run on a handful of threads (the last on one). Kept as the earlier CUDA port's
// figure of what merge sort costs when it is not partitioned.
#include "strategies/broad/sweep/merge_levels.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_gpu_merge_port(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-merge-port");
  return std::make_unique<gpu::MergeSortSweep>(options, sweep_axis_of(values),
                                               0);  // chunk 0: a whole pair of runs a thread
}

}  // namespace collide
