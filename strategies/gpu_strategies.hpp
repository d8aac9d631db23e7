#pragma once
// Factories of the GPU strategies (built when CUDA is); each throws UnsupportedError without a GPU.
#include <memory>

#include "strategies/broad_phase.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/registry.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_gpu_brute(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_odd_even(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_merge_port(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_radix(const StrategyOptions& options);
std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_bfs(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_dfs(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_warp(const StrategyOptions& options);
std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options);

}  // namespace collide
