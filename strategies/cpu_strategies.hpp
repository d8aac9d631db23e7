#pragma once
// Factories of the CPU strategies, one source file each; the registry lists them.
#include <memory>

#include "strategies/broad_phase.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/registry.hpp"

namespace collide {

template <class T>
struct ObbForest;  // strategies/narrow/obb_tree/tree.hpp

std::unique_ptr<BroadPhase> make_brute_force(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_linked_list(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<BroadPhase> make_sort_sweep(const StrategyOptions& options, const OptionValues& values);
OptionSchema sort_sweep_options();
std::unique_ptr<BroadPhase> make_cell_sweep(const StrategyOptions& options, const OptionValues& values);
OptionSchema cell_sweep_options();
Policy cell_sweep_policy();

std::unique_ptr<NarrowPhase> make_all_triangles(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_obb_tree(const StrategyOptions& options, const OptionValues& values);
/// The trees of an obb-tree in double (not float), as its prepare() built them: for a narrow phase
/// that hands it pairs and walks the same trees itself, rather than build them twice.
const ObbForest<double>& obb_tree_forest(const NarrowPhase& obb_tree);
std::unique_ptr<NarrowPhase> make_spheres(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_shapes(const StrategyOptions& options, const OptionValues& values);

}  // namespace collide
