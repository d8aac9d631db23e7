// broad `gpu-cell-sweep`: sort and sweep inside the columns of a grid across the sweep axis
// (collide/cell_sweep.hpp, the same code as the CPU's cell-sweep). A frame: one reduction of the
// boxes' extent, one key per object, CUB's radix sort, the column starts, then one thread per
// sorted object meeting its own column and four neighbouring ones (or, `--sweep-threads 5`, one
// thread per object and column): O(N) box tests where the plain sweep does O(N^5/3).
#include <string>

#include "collide/cell_sweep.hpp"
#include "collide/error.hpp"
#include "gpu/gpu_broad_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;
using gpu::ReducedExtent;

// Every thread works the plan out from the same reduced extent: cheaper than a launch to store it.
__global__ void cell_keys(const Aabb* boxes, uint32_t n, const ReducedExtent* extent, int fixed_axis, uint32_t* keys,
                          uint32_t* ids) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const CellPlan plan = plan_cells(gpu::decode(*extent), n, fixed_axis);
  keys[i] = cell_sweep_key(plan, boxes[i]);
  ids[i] = i;
}

// After the sort: where each column starts.
__global__ void column_starts(const uint32_t* keys, uint32_t n, const ReducedExtent* extent, int fixed_axis,
                              uint32_t* starts) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  mark_column_starts(k, keys, n, plan_cells(gpu::decode(*extent), n, fixed_axis), starts);
}

__global__ void cell_sweep(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes, const uint32_t* starts,
                           uint32_t n, const ReducedExtent* extent, int fixed_axis, PairSink sink) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (k < n) {
    const CellPlan plan = plan_cells(gpu::decode(*extent), n, fixed_axis);
    cell_sweep_from(k, keys, ids, boxes, starts, n, plan, push);
  }
  push.flush();
}

// A thread per (object, column): the same pairs as cell_sweep, each from the column that owns it.
__global__ void cell_sweep_by_column(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes,
                                     const uint32_t* starts, uint32_t n, const ReducedExtent* extent, int fixed_axis,
                                     PairSink sink) {
  const uint32_t t = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (t < n * uint32_t(kSweepColumns)) {
    const CellPlan plan = plan_cells(gpu::decode(*extent), n, fixed_axis);
    const uint32_t k = t / kSweepColumns;
    cell_sweep_column(sweep_origin(k, ids, boxes, plan), int(t % kSweepColumns), keys, ids, boxes, starts, n, plan, push);
  }
  push.flush();
}

class GpuCellSweep final : public gpu::KeySortPhase {
 public:
  using KeySortPhase::KeySortPhase;

 protected:
  void restart(uint32_t objects) override {
    require_sweep_axis(options_);
    reserve_keys(objects);
    starts_.reserve(kColumnStartsSize);
  }
  void order(const Aabb* boxes, uint32_t n) override {
    if (n == 0) return;
    gpu::reduce_frame_extent(boxes, n, extent_.data(), stream_, tally_);
    launch_per_item(n, cell_keys, boxes, n, extent_.data(), options_.sweep_axis, keys_.data(), ids_.data());
    radix_sort(n);
    launch_per_item(n, column_starts, keys_.data(), n, extent_.data(), options_.sweep_axis, starts_.data());
  }
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n == 0) return;
    if (options_.sweep_threads == kSweepColumns)
      launch_per_item(n * uint32_t(kSweepColumns), cell_sweep_by_column, keys_.data(), ids_.data(), boxes,
                      starts_.data(), n, extent_.data(), options_.sweep_axis, sink);
    else
      launch_per_item(n, cell_sweep, keys_.data(), ids_.data(), boxes, starts_.data(), n, extent_.data(),
                      options_.sweep_axis, sink);
  }

 private:
  gpu::DeviceBuffer<uint32_t> starts_;
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options) {
  if (options.sweep_threads != 1 && options.sweep_threads != kSweepColumns)
    throw UnsupportedError("gpu-cell-sweep: --sweep-threads is 1 or " + std::to_string(kSweepColumns) + ", not " +
                           std::to_string(options.sweep_threads));
  gpu::require_device("gpu-cell-sweep");
  return std::make_unique<GpuCellSweep>(options);
}

}  // namespace collide
