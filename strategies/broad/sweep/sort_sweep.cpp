// broad `sort-sweep`: each frame, sort the boxes by their minimum on one axis and sweep the sorted
// array; each box is tested only against those that start before it ends. `--order previous`
// repairs the previous frame's order by insertion instead of sorting afresh: under coherent motion
// few boxes pass each other, so the repair is near linear (on one thread; the fresh sort, the boxes
// and the sweep spread over threads, --threads).
#include <algorithm>
#include <numeric>

#include "strategies/cpu_strategies.hpp"
#include "strategies/parallel.hpp"

namespace collide {
namespace {

/// sort-sweep's own options, resolved.
struct SortSweepPolicy {
  int axis = -1;            ///< -1: the axis of largest spread, each frame
  bool keep_order = false;  ///< repair the previous frame's order (--order previous)
};

class SortSweep final : public BoxBroadPhase {
 public:
  SortSweep(BoundsKind bounds, bool keep_unmoved, const SortSweepPolicy& policy, int threads)
      : BoxBroadPhase(bounds, keep_unmoved, threads), policy_(policy) {}

 protected:
  void restart(std::size_t) override { order_.clear(); }
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const std::size_t n = boxes.size();
    const int t = parallel::threads_for(n, threads());
    const int axis = policy_.axis >= 0 ? policy_.axis
                                       : axis_of_largest_spread(parallel::frame_extent(boxes.data(), n, t), n);
    const auto before = [&](uint32_t a, uint32_t b) { return boxes[a].lo[axis] < boxes[b].lo[axis]; };
    if (policy_.keep_order && order_.size() == n && axis == last_axis_) {
      for (std::size_t k = 1; k < order_.size(); ++k)
        for (std::size_t j = k; j > 0 && before(order_[j], order_[j - 1]); --j) std::swap(order_[j], order_[j - 1]);
    } else {
      // By (minimum, object): a total order, so that the order is the same for any thread count.
      entries_.resize(n);
      parallel::for_parts(n, std::size_t(t), t, false, [&](std::size_t begin, std::size_t end) {
        for (std::size_t i = begin; i < end; ++i) entries_[i] = {boxes[i].lo[axis], uint32_t(i)};
      });
      parallel::sort(entries_, scratch_, t);
      order_.resize(n);
      parallel::for_parts(n, std::size_t(t), t, false, [&](std::size_t begin, std::size_t end) {
        for (std::size_t k = begin; k < end; ++k) order_[k] = entries_[k].second;
      });
    }
    last_axis_ = axis;
    // Each position's pairs depend on the order alone; the parts are joined in order.
    parallel::gather(n, t, part_pairs_, out, [&](std::size_t begin, std::size_t end, std::vector<Pair>& part) {
      for (std::size_t k = begin; k < end; ++k) {
        const Aabb& a = boxes[order_[k]];
        for (std::size_t m = k + 1; m < n && boxes[order_[m]].lo[axis] <= a.hi[axis]; ++m)
          if (overlaps(a, boxes[order_[m]])) part.push_back(canonical_pair(order_[k], order_[m]));
      }
    });
  }

 private:
  SortSweepPolicy policy_;
  std::vector<uint32_t> order_;  ///< the boxes by their minimum on last_axis_
  int last_axis_ = -1;
  std::vector<std::pair<double, uint32_t>> entries_, scratch_;
  std::vector<std::vector<Pair>> part_pairs_;  ///< each part's pairs, joined in order
};

}  // namespace

OptionSchema sort_sweep_options() {
  return {sweep_axis_option(),
          threads_option(),
          {.name = "order",
           .help = "sort-sweep: sort the boxes afresh each frame (fresh) or repair the previous frame's order by "
                   "insertion (previous)",
           .default_value = "fresh",
           .choices = {"fresh", "previous"}}};
}

std::unique_ptr<BroadPhase> make_sort_sweep(const StrategyOptions& options, const OptionValues& values) {
  return std::make_unique<SortSweep>(options.bounds, options.keep_unmoved,
                                     SortSweepPolicy{sweep_axis_of(values), values.text("order") == "previous"},
                                     threads_of(values));
}

}  // namespace collide
