// broad `brute-force`: every pair of boxes, the reference for the broad phase.
#include "strategies/cpu_strategies.hpp"

namespace collide {
namespace {

class BruteForce final : public BoxBroadPhase {
 public:
  using BoxBroadPhase::BoxBroadPhase;

 protected:
  void restart(std::size_t) override {}
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const auto n = uint32_t(boxes.size());
    for (uint32_t i = 0; i < n; ++i)
      for (uint32_t j = i + 1; j < n; ++j)
        if (overlaps(boxes[i], boxes[j])) out.push_back({i, j});
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_brute_force(const StrategyOptions& options, const OptionValues&) {
  return std::make_unique<BruteForce>(options.bounds, options.keep_unmoved);
}

}  // namespace collide
