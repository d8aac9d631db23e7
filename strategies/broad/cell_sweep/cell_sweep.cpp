// broad `cell-sweep`: sort and sweep inside the columns of a grid across the sweep axis
// (collide/cell_sweep.hpp): the plain sweep's single sort, without its N^(2/3) neighbours per
// object at fixed density. The CPU twin of gpu-cell-sweep, running the same key and sweep code.
#include <algorithm>
#include <cfloat>
#include <numeric>

#include "strategies/broad/cell_sweep/cell_sweep.hpp"
#include "strategies/cpu_strategies.hpp"

namespace collide {
namespace {

constexpr LargeBoxPolicy kLargeBoxPolicy{};

class CellSweep final : public BoxBroadPhase {
 public:
  CellSweep(BoundsKind bounds, bool keep_unmoved, int fixed_axis, bool large_apart)
      : BoxBroadPhase(bounds, keep_unmoved), fixed_axis_(fixed_axis), large_apart_(large_apart) {}

 protected:
  void restart(std::size_t) override {}
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const auto n = uint32_t(boxes.size());
    FrameExtent extent = frame_extent(boxes.data(), n);
    LargeBoxes large;
    if (large_apart_) {
      uint32_t bins[cells::kSizeBins] = {};
      for (const Aabb& b : boxes) ++bins[cells::size_bin(b)];
      large = large_boxes(bins, n, extent, kLargeBoxPolicy);
    }
    if (large.count) {  // the grid spans the boxes it keeps
      for (int k = 0; k < 3; ++k) {
        extent.lo[k] = DBL_MAX;
        extent.hi[k] = -DBL_MAX;
      }
      for (const Aabb& b : boxes)
        if (cells::size_bin(b) < large.from_bin)
          for (int k = 0; k < 3; ++k) {
            extent.lo[k] = std::min(extent.lo[k], b.lo[k]);
            extent.hi[k] = std::max(extent.hi[k], b.hi[k]);
          }
    }
    const CellPlan plan = plan_cells(extent, n, fixed_axis_, large);
    entries_.resize(n);
    for (uint32_t i = 0; i < n; ++i) entries_[i] = {cell_sweep_key(plan, boxes[i]), i};
    std::sort(entries_.begin(), entries_.end());
    keys_.resize(n);
    ids_.resize(n);
    starts_.resize(kColumnStartsSize);
    sorted_boxes_.resize(n);
    for (uint32_t k = 0; k < n; ++k) {
      std::tie(keys_[k], ids_[k]) = entries_[k];
      sorted_boxes_[k] = boxes[ids_[k]];
    }
    for (uint32_t k = 0; k < n; ++k) mark_column_starts(k, keys_.data(), n, plan, starts_.data());
    for (uint32_t k = 0; k < n; ++k)
      cell_sweep_from(k, keys_.data(), ids_.data(), sorted_boxes_.data(), starts_.data(), n, plan,
                      [&](Pair p) { out.push_back(p); });
  }

 private:
  int fixed_axis_;
  bool large_apart_;
  std::vector<std::pair<uint32_t, uint32_t>> entries_;
  std::vector<uint32_t> keys_, ids_, starts_;
  std::vector<Aabb> sorted_boxes_;
};

}  // namespace

std::unique_ptr<BroadPhase> make_cell_sweep(const StrategyOptions& options, const OptionValues& values) {
  return std::make_unique<CellSweep>(options.bounds, options.keep_unmoved, sweep_axis_of(values),
                                     large_boxes_apart(values));
}

OptionSchema cell_sweep_options() { return {sweep_axis_option(), large_boxes_option()}; }

Policy cell_sweep_policy() {
  return {{"large_boxes", {{"most", kLargeBoxPolicy.most}, {"least_narrowing", kLargeBoxPolicy.least_narrowing}}}};
}

}  // namespace collide
