#pragma once
// Factories, option schemas and policies of the GPU strategies (built where CUDA is); each factory
// throws UnsupportedError without a GPU. The registry lists them.
#include <memory>

#include "strategies/broad_phase.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/registry.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_gpu_brute(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_gpu_odd_even(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_gpu_merge_port(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_gpu_merge_path(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_gpu_radix(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options, const OptionValues& values);
OptionSchema gpu_cell_sweep_options();
Policy gpu_cell_sweep_policy();
std::unique_ptr<BroadPhase> make_gpu_lbvh(const StrategyOptions& options, const OptionValues& values);
Policy gpu_lbvh_policy();

std::unique_ptr<NarrowPhase> make_gpu_bfs(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_gpu_dfs(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_gpu_warp(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_gpu_spheres(const StrategyOptions& options, const OptionValues& values);
/// gpu-dfs's and gpu-warp's options: the depth of their bounded stacks.
OptionSchema gpu_stack_options();
/// gpu-warp's: gpu_stack_options and how it decides pairs of small meshes.
OptionSchema gpu_warp_options();
Policy gpu_warp_policy();
/// gpu_warp_options and which convex polytopes gpu-spheres decides as such.
OptionSchema gpu_spheres_options();
std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options, const OptionValues& values);
OptionSchema gpu_all_triangles_options();
Policy gpu_all_triangles_policy();

}  // namespace collide
