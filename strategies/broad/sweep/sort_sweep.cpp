// broad `sort-sweep`: each frame, sort the boxes by their minimum on one axis and sweep the sorted
// array; each box is tested only against those that start before it ends.
#include <algorithm>
#include <numeric>

#include "strategies/cpu_strategies.hpp"

namespace collide {
namespace {

class SortSweep final : public BoxBroadPhase {
 public:
  SortSweep(BoundsKind bounds, int fixed_axis) : BoxBroadPhase(bounds), fixed_axis_(fixed_axis) {}

 protected:
  void restart(std::size_t) override {}
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const int axis =
        fixed_axis_ >= 0 ? fixed_axis_ : axis_of_largest_spread(frame_extent(boxes.data(), boxes.size()), boxes.size());
    order_.resize(boxes.size());
    std::iota(order_.begin(), order_.end(), 0u);
    std::sort(order_.begin(), order_.end(), [&](uint32_t a, uint32_t b) { return boxes[a].lo[axis] < boxes[b].lo[axis]; });
    for (std::size_t k = 0; k < order_.size(); ++k) {
      const Aabb& a = boxes[order_[k]];
      for (std::size_t m = k + 1; m < order_.size() && boxes[order_[m]].lo[axis] <= a.hi[axis]; ++m)
        if (overlaps(a, boxes[order_[m]])) out.push_back(canonical_pair(order_[k], order_[m]));
    }
  }

 private:
  int fixed_axis_;
  std::vector<uint32_t> order_;
};

}  // namespace

OptionSchema sort_sweep_options() { return {sweep_axis_option()}; }

std::unique_ptr<BroadPhase> make_sort_sweep(const StrategyOptions& options, const OptionValues& values) {
  return std::make_unique<SortSweep>(options.bounds, sweep_axis_of(values));
}

}  // namespace collide
