// broad `sort-sweep`: each frame, sort the boxes by their minimum on one axis and sweep the sorted
// array; each box is tested only against those that start before it ends. `--order previous`
// repairs the previous frame's order by insertion instead of sorting afresh: under coherent motion
// few boxes pass each other, so the repair is near linear.
#include <algorithm>
#include <numeric>

#include "strategies/cpu_strategies.hpp"

namespace collide {
namespace {

/// sort-sweep's own options, resolved.
struct SortSweepPolicy {
  int axis = -1;            ///< -1: the axis of largest spread, each frame
  bool keep_order = false;  ///< repair the previous frame's order (--order previous)
};

class SortSweep final : public BoxBroadPhase {
 public:
  SortSweep(BoundsKind bounds, bool keep_unmoved, const SortSweepPolicy& policy)
      : BoxBroadPhase(bounds, keep_unmoved), policy_(policy) {}

 protected:
  void restart(std::size_t) override { order_.clear(); }
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const int axis = policy_.axis >= 0 ? policy_.axis
                                       : axis_of_largest_spread(frame_extent(boxes.data(), boxes.size()), boxes.size());
    const auto before = [&](uint32_t a, uint32_t b) { return boxes[a].lo[axis] < boxes[b].lo[axis]; };
    if (policy_.keep_order && order_.size() == boxes.size() && axis == last_axis_) {
      for (std::size_t k = 1; k < order_.size(); ++k)
        for (std::size_t j = k; j > 0 && before(order_[j], order_[j - 1]); --j) std::swap(order_[j], order_[j - 1]);
    } else {
      order_.resize(boxes.size());
      std::iota(order_.begin(), order_.end(), 0u);
      std::sort(order_.begin(), order_.end(), before);
    }
    last_axis_ = axis;
    for (std::size_t k = 0; k < order_.size(); ++k) {
      const Aabb& a = boxes[order_[k]];
      for (std::size_t m = k + 1; m < order_.size() && boxes[order_[m]].lo[axis] <= a.hi[axis]; ++m)
        if (overlaps(a, boxes[order_[m]])) out.push_back(canonical_pair(order_[k], order_[m]));
    }
  }

 private:
  SortSweepPolicy policy_;
  std::vector<uint32_t> order_;  ///< the boxes by their minimum on last_axis_
  int last_axis_ = -1;
};

}  // namespace

OptionSchema sort_sweep_options() {
  return {sweep_axis_option(),
          {.name = "order",
           .help = "sort-sweep: sort the boxes afresh each frame (fresh) or repair the previous frame's order by "
                   "insertion (previous)",
           .default_value = "fresh",
           .choices = {"fresh", "previous"}}};
}

std::unique_ptr<BroadPhase> make_sort_sweep(const StrategyOptions& options, const OptionValues& values) {
  return std::make_unique<SortSweep>(options.bounds, options.keep_unmoved,
                                     SortSweepPolicy{sweep_axis_of(values), values.text("order") == "previous"});
}

}  // namespace collide
