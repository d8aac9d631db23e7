#pragma once
// Factories of the GPU strategies (built when CUDA is); each throws UnsupportedError without a GPU.
#include <memory>

#include "broad_phase.hpp"
#include "narrow_phase.hpp"
#include "registry.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_gpu_brute(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_odd_even(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_merge_seed(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_radix(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_bfs(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_dfs(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_warp(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options);

/// A bare CUB radix sort of n (key, value) pairs, the broad phase's yardstick in the benchmarks.
class CubSortReference {
 public:
  explicit CubSortReference(uint32_t n);
  ~CubSortReference();
  /// Sorts once; returns the device time in seconds (CUDA events).
  double run();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace collide
