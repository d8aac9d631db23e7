#pragma once
// Factories of the peers: the libraries users would pick instead, each as a broad and a narrow
// phase, built where their Debian packages are (COLLIDE_HAVE_FCL, COLLIDE_HAVE_BULLET).
#include <memory>

#include "strategies/broad_phase.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/registry.hpp"

namespace collide {

std::unique_ptr<BroadPhase> make_fcl_broad(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_fcl_narrow(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_fcl_obb_narrow(const StrategyOptions& options, const OptionValues& values);

std::unique_ptr<BroadPhase> make_bullet_broad(const StrategyOptions& options, const OptionValues& values);
std::unique_ptr<NarrowPhase> make_bullet_narrow(const StrategyOptions& options, const OptionValues& values);

}  // namespace collide
