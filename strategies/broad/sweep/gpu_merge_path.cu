// broad `gpu-merge-path`: bottom-up merge sort where each thread writes a fixed number of outputs,
// starting where the merge path crosses its first output (found by binary search), so every level
// keeps every thread busy however few and long the runs become.
#include "strategies/broad/sweep/merge_levels.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

constexpr uint32_t kOutputsPerThread = 8;  // enough sequential work to pay for the search

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-merge-path");
  return std::make_unique<gpu::MergeSortSweep>(options, sweep_axis_of(values), kOutputsPerThread);
}

}  // namespace collide
