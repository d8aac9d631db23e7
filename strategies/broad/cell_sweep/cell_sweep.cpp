// broad `cell-sweep`: sort and sweep inside the columns of a grid across the sweep axis
// (collide/cell_sweep.hpp): the plain sweep's single sort, without its N^(2/3) neighbours per
// object at fixed density. The CPU twin of gpu-cell-sweep, running the same key and sweep code; the
// keys, the sort and the sweep spread over threads (--threads).
#include <algorithm>
#include <cfloat>
#include <numeric>

#include "strategies/broad/cell_sweep/cell_sweep.hpp"
#include "strategies/cpu_strategies.hpp"
#include "strategies/parallel.hpp"

namespace collide {
namespace {

class CellSweep final : public BoxBroadPhase {
 public:
  CellSweep(BoundsKind bounds, bool keep_unmoved, int fixed_axis, bool large_apart, int threads)
      : BoxBroadPhase(bounds, keep_unmoved, threads), fixed_axis_(fixed_axis), large_apart_(large_apart) {}

 protected:
  void restart(std::size_t) override {}
  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    const auto n = uint32_t(boxes.size());
    const int t = parallel::threads_for(n, threads());
    // Each loop below writes each position from its own inputs alone, the sort's keys are unique
    // (key, id) entries, and the sweep's parts are joined in order: the pairs, in their order, are
    // one thread's.
    const auto each = [&](auto&& body) {
      parallel::for_parts(n, std::size_t(t), t, false, [&](std::size_t begin, std::size_t end) {
        for (std::size_t k = begin; k < end; ++k) body(uint32_t(k));
      });
    };
    FrameExtent extent = parallel::frame_extent(boxes.data(), n, t);
    LargeBoxes large;
    if (large_apart_) {
      uint32_t bins[cells::kSizeBins] = {};
      count_size_bins(boxes, t, bins);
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
    each([&](uint32_t i) { entries_[i] = {cell_sweep_key(plan, boxes[i]), i}; });
    parallel::sort(entries_, scratch_, t);
    keys_.resize(n);
    ids_.resize(n);
    starts_.resize(kColumnStartsSize);
    sorted_boxes_.resize(n);
    each([&](uint32_t k) {
      std::tie(keys_[k], ids_[k]) = entries_[k];
      sorted_boxes_[k] = boxes[ids_[k]];
    });
    each([&](uint32_t k) { mark_column_starts(k, keys_.data(), n, plan, starts_.data()); });
    // A position's sweep costs what its neighbourhood holds: the parts are handed out as threads free up.
    parallel::gather(n, t, part_pairs_, out, [&](std::size_t begin, std::size_t end, std::vector<Pair>& part) {
      for (std::size_t k = begin; k < end; ++k)
        cell_sweep_from(uint32_t(k), keys_.data(), ids_.data(), sorted_boxes_.data(), starts_.data(), n, plan,
                        [&](Pair p) { part.push_back(p); });
    });
  }

 private:
  /// The boxes of each size class, counted over fixed blocks of boxes.
  static void count_size_bins(std::span<const Aabb> boxes, int threads, uint32_t* bins) {
    constexpr std::size_t kBlock = 16384;
    const std::size_t blocks = (boxes.size() + kBlock - 1) / kBlock;
    std::vector<uint32_t> counts(blocks * cells::kSizeBins, 0);
    parallel::for_each_index(blocks, threads, false, [&](std::size_t b) {
      const std::size_t end = std::min(boxes.size(), (b + 1) * kBlock);
      for (std::size_t i = b * kBlock; i < end; ++i) ++counts[b * cells::kSizeBins + cells::size_bin(boxes[i])];
    });
    for (std::size_t b = 0; b < blocks; ++b)
      for (int c = 0; c < cells::kSizeBins; ++c) bins[c] += counts[b * cells::kSizeBins + c];
  }

  int fixed_axis_;
  bool large_apart_;
  std::vector<std::pair<uint32_t, uint32_t>> entries_, scratch_;
  std::vector<uint32_t> keys_, ids_, starts_;
  std::vector<Aabb> sorted_boxes_;
  std::vector<std::vector<Pair>> part_pairs_;  ///< each part's pairs, joined in order
};

}  // namespace

std::unique_ptr<BroadPhase> make_cell_sweep(const StrategyOptions& options, const OptionValues& values) {
  return std::make_unique<CellSweep>(options.bounds, options.keep_unmoved, sweep_axis_of(values),
                                     large_boxes_apart(values), threads_of(values));
}

OptionSchema cell_sweep_options() { return {sweep_axis_option(), large_boxes_option(), threads_option()}; }

Policy cell_sweep_policy() {
  return {{"large_boxes", {{"most", kLargeBoxPolicy.most}, {"least_narrowing", kLargeBoxPolicy.least_narrowing}}}};
}

}  // namespace collide
