// broad `gpu-cell-sweep`: sort and sweep inside the columns of a grid across the sweep axis
// (cell_sweep.hpp, the same code as the CPU's cell-sweep). A frame: the boxes, with the
// reduction of their extent (its last block makes the grid's plan) and each box's key by the plan
// of the frame before, where the boxes still fit it (else a kernel keys them again); CUB's radix
// sort; the column starts, with each box gathered into sorted order as a 32-byte record (float
// bounds, object, key); then one thread per sorted object meeting its own column and four
// neighbouring ones (or, `--sweep-threads 5`, one thread per object and column; or `32`, a warp
// per object; auto picks by the frame's size): O(N) box tests where the plain sweep does O(N^5/3).
// `--one-block on` runs a frame of up to 4,096 objects in one block instead (measured slower: the
// comparison). Every kernel after the box kernel but CUB's is launched as a programmatic dependent
// of the one before (gpu::launch_dependent), placed while that one's last blocks run
// (docs/decisions/dependent-launches.md).
#include <algorithm>
#include <cfloat>
#include <cub/block/block_radix_sort.cuh>
#include <string>

#include "collide/error.hpp"
#include "strategies/broad/cell_sweep/cell_sweep.hpp"
#include "strategies/broad/float_bounds.cuh"
#include "strategies/broad/gpu_broad_phase.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;

// The keys again, where the box kernel did not make them with this frame's plan: the first frame,
// and frames the grid of the frame before no longer serves (keys_still_serve). In every other frame
// each thread reads the plan's flag and stops: a pass over the boxes saved.
__global__ void rekey_cells(const Aabb* boxes, uint32_t n, const CellPlan* plan, uint32_t* keys, uint32_t* ids) {
  gpu::wait_for_previous_kernel();  // the box kernel's (launch_dependent)
  if (!plan->rekey) return;
  const CellPlan& p = *plan;  // read where used: a copy indexed by its axes would go to the stack
  for (uint32_t i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += gridDim.x * blockDim.x) {
    keys[i] = cell_sweep_key(p, boxes[i]);
    ids[i] = i;
  }
}

/// A box as the sweeps walk it, one 32-byte sector: its bounds as offsets from the plan's origin,
/// rounded outward to float, its object and its key. A walk took three loads a box before (key,
/// 48-byte double box, object) and the gather 64 bytes of scattered reads a box. Rounded outward,
/// float bounds that miss prove the double boxes apart; those that overlap by more than a float
/// step prove them touching (surely_overlap); only the rest read the double boxes.
struct alignas(16) SweepRecord {
  float lo[3], hi[3];
  uint32_t id, key;
};
static_assert(sizeof(SweepRecord) == 32);

__device__ __forceinline__ SweepRecord sweep_record(const Aabb& b, uint32_t id, uint32_t key, const CellPlan& p) {
  SweepRecord r;
  gpu::outward_offsets(b, p.origin, r.lo, r.hi);
  r.id = id;
  r.key = key;
  return r;
}

using gpu::load_record;
using gpu::store_record;

/// The boxes' own test (closed boxes), the doubles read only where the floats cannot tell.
__device__ __forceinline__ bool records_overlap(const SweepRecord& a, const SweepRecord& b, const Aabb* boxes) {
  return gpu::may_overlap(a, b) && (gpu::surely_overlap(a, b) || overlaps(boxes[a.id], boxes[b.id]));
}

/// v[axis] without indexing by a variable, which would put the record on the stack.
__device__ __forceinline__ float along(const float (&v)[3], int axis) {
  return axis == 0 ? v[0] : axis == 1 ? v[1] : v[2];
}

/// SweepOrigin from a record: the column from the key, and the span a neighbour's key may lie in
/// from the float bounds, which bound the double ones' (see cell_sweep.hpp's sweep_origin).
struct RecordOrigin {
  uint32_t k;
  SweepRecord record;
  int cu, cv;
  uint32_t first, last;
};

__device__ __forceinline__ RecordOrigin record_origin(uint32_t k, const SweepRecord* records, const CellPlan& p) {
  RecordOrigin o;
  o.k = k;
  o.record = load_record(records + k);
  const uint32_t column = cells::column_of_key(p, o.record.key);
  o.cu = int(column >> p.v_bits);
  o.cv = int(column & ((1u << p.v_bits) - 1));
  const double lo = along(o.record.lo, p.axis), hi = along(o.record.hi, p.axis);
  // hi is at least the double maximum's offset, so no overlapping neighbour's key lies past last.
  o.last = cells::quantize_offset(p, hi);
  // An overlapping neighbour's minimum lies at most `reach` before this one's; its offset, rounded
  // to nearest, at most 3 units of rounding of (|lo| + reach) further, widened here past that and
  // the rounding of this sum itself.
  o.first = cells::quantize_offset(p, lo - (cells::widened(p.reach) + 8 * DBL_EPSILON * (fabs(lo) + p.reach)));
  return o;
}

template <class Push>
__device__ __forceinline__ void sweep_record_column(const RecordOrigin& o, int c, const uint32_t* keys,
                                                    const SweepRecord* records, const Aabb* boxes,
                                                    const uint32_t* starts, uint32_t n, const CellPlan& p, Push& push) {
  if (o.record.key == cells::large_key(p)) return;  // left out of the grid: large_record_pairs
  const ColumnSpan s = column_span(o, c, starts, n, p);
  if (s.empty) return;
  uint32_t m = s.begin + (c > 0 ? lower_bound_key(keys + s.begin, s.end - s.begin, s.lowest) : 0);
  for (; m < s.end; ++m) {
    const SweepRecord r = load_record(records + m);
    if (r.key > s.highest) break;
    if (records_overlap(o.record, r, boxes)) push(canonical_pair(o.record.id, r.id));
  }
}

/// The pairs of the box at sorted position k with the boxes left out of the grid (cell_sweep.hpp's
/// large_box_pairs), from `lane` of `lanes` on.
template <class Push>
__device__ __forceinline__ void large_record_pairs(uint32_t k, const SweepRecord& own, const SweepRecord* records,
                                                   const Aabb* boxes, uint32_t n, const CellPlan& p, Push& push,
                                                   uint32_t lane = 0, uint32_t lanes = 1) {
  for (uint32_t m = first_large_partner(k, n, p) + lane; m < n; m += lanes) {
    const SweepRecord r = load_record(records + m);
    if (records_overlap(own, r, boxes)) push(canonical_pair(own.id, r.id));
  }
}

// After the sort: where each column starts, and the boxes in sorted order as records, for the
// sweep to read as it walks them.
__global__ void column_starts(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes, uint32_t n,
                              const CellPlan* plan, uint32_t* starts, SweepRecord* records) {
  gpu::wait_for_previous_kernel();  // the sort's (launch_dependent)
  gpu::let_next_kernel_start();     // the sweep's blocks take the SMs this kernel's leave
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  const CellPlan p = *plan;  // in registers: the stores to starts might alias it
  mark_column_starts(k, keys, n, p, starts);
  const uint32_t id = ids[k];
  store_record(records + k, sweep_record(boxes[id], id, keys[k], p));
}

__global__ void cell_sweep(const uint32_t* keys, const SweepRecord* records, const Aabb* boxes, const uint32_t* starts,
                           uint32_t n, const CellPlan* plan, PairSink sink) {
  gpu::wait_for_previous_kernel();  // column_starts' (launch_dependent)
  gpu::let_next_kernel_start();     // publish_count's one thread
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (k < n) {
    const CellPlan& p = *plan;
    const RecordOrigin o = record_origin(k, records, p);
    for (int c = 0; c < kSweepColumns; ++c) sweep_record_column(o, c, keys, records, boxes, starts, n, p, push);
    large_record_pairs(k, o.record, records, boxes, n, p, push);
  }
  push.flush();
}

// A thread per (object, column): the same pairs as cell_sweep, each from the column that owns it.
__global__ void cell_sweep_by_column(const uint32_t* keys, const SweepRecord* records, const Aabb* boxes,
                                     const uint32_t* starts, uint32_t n, const CellPlan* plan, PairSink sink) {
  gpu::wait_for_previous_kernel();  // column_starts' (launch_dependent)
  gpu::let_next_kernel_start();     // publish_count's one thread
  const uint32_t t = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (t < n * uint32_t(kSweepColumns)) {
    const CellPlan& p = *plan;
    const RecordOrigin o = record_origin(t / kSweepColumns, records, p);
    sweep_record_column(o, int(t % kSweepColumns), keys, records, boxes, starts, n, p, push);
    if (t % kSweepColumns == 0) large_record_pairs(o.k, o.record, records, boxes, n, p, push);
  }
  push.flush();
}

// A warp per object, for frames too small to fill the card a thread an object, where a thread's
// walk along a column is a chain of dependent loads: the lanes read 32 consecutive positions of a
// column span at once (coalesced), and the warp stops at the first block of them that passes the
// span's highest key. Short spans are read from their start rather than searched. The same spans
// as sweep_record_column, so the same pairs.
__global__ void cell_sweep_by_warp(const uint32_t* keys, const SweepRecord* records, const Aabb* boxes,
                                   const uint32_t* starts, uint32_t n, const CellPlan* plan, PairSink sink) {
  gpu::wait_for_previous_kernel();  // column_starts' (launch_dependent)
  gpu::let_next_kernel_start();     // publish_count's one thread
  const uint32_t k = (blockIdx.x * blockDim.x + threadIdx.x) / 32, lane = threadIdx.x & 31;
  gpu::WarpBatchedPush<> push(sink);
  if (k < n) {  // the same for the whole warp
    const CellPlan& p = *plan;
    const RecordOrigin o = record_origin(k, records, p);
    large_record_pairs(k, o.record, records, boxes, n, p, push, lane, 32);
    for (int c = 0; c < kSweepColumns && o.record.key != cells::large_key(p); ++c) {
      const ColumnSpan s = column_span(o, c, starts, n, p);
      if (s.empty) continue;
      uint32_t from = s.begin;
      if (c > 0 && s.end - s.begin > 64) from += lower_bound_key(keys + s.begin, s.end - s.begin, s.lowest);
      for (; from < s.end; from += 32) {
        const uint32_t m = from + lane;
        const uint32_t key = m < s.end ? keys[m] : 0xffffffffu;
        const bool past = m >= s.end || key > s.highest;
        if (!past && key >= s.lowest) {
          const SweepRecord r = load_record(records + m);
          if (records_overlap(o.record, r, boxes)) push(canonical_pair(o.record.id, r.id));
        }
        if (__any_sync(0xffffffffu, past)) break;
      }
    }
  }
  push.flush();
}

// One block for a frame of few objects (--one-block on). At the earlier CUDA port's sizes a frame's
// broad phase is a chain of short kernels, each paying its launch and its ramp: here the keys, their
// sort, the column starts and the sweep are one launch, and the sweep's walks (chains of dependent
// loads) read keys, objects and boxes from shared memory. It trades the launches for the sweep's
// arithmetic on one SM, which costs more (docs/decisions/one-block-off.md): off by default,
// kept as the comparison.
constexpr unsigned kOneBlockThreads = 1024;
constexpr uint32_t kOneBlockObjects = 4 * kOneBlockThreads;
constexpr unsigned kOneBlockItems = kOneBlockObjects / kOneBlockThreads;  // keys a thread sorts
// Every plan of up to kOneBlockObjects boxes has at most this many columns (cells::column_bits).
constexpr uint32_t kOneBlockStarts = (1u << cells::column_bits(kOneBlockObjects)) + 1;
using OneBlockSort = cub::BlockRadixSort<uint32_t, kOneBlockThreads, kOneBlockItems, uint32_t>;

/// The dynamic shared memory of one_block_cell_sweep: keys and objects in sorted order, the column
/// starts, then the sort's scratch, which the sorted boxes take over once the sort is done (the
/// boxes are the larger: the kernel asserts it where the device's scratch size is known).
struct OneBlockLayout {
  static constexpr std::size_t keys = 0;
  static constexpr std::size_t ids = keys + sizeof(uint32_t) * kOneBlockObjects;
  static constexpr std::size_t starts = ids + sizeof(uint32_t) * kOneBlockObjects;
  static constexpr std::size_t shared = (starts + sizeof(uint32_t) * kOneBlockStarts + 15) / 16 * 16;
  static constexpr std::size_t bytes = shared + sizeof(Aabb) * kOneBlockObjects;
};

__global__ void __launch_bounds__(kOneBlockThreads)
    one_block_cell_sweep(const Aabb* boxes, uint32_t n, const CellPlan* plan_in, PairSink sink) {
  static_assert(sizeof(OneBlockSort::TempStorage) <= sizeof(Aabb) * kOneBlockObjects);
  extern __shared__ __align__(16) unsigned char shared[];
  auto* keys = reinterpret_cast<uint32_t*>(shared + OneBlockLayout::keys);
  auto* ids = reinterpret_cast<uint32_t*>(shared + OneBlockLayout::ids);
  auto* starts = reinterpret_cast<uint32_t*>(shared + OneBlockLayout::starts);
  auto& sort_storage = *reinterpret_cast<OneBlockSort::TempStorage*>(shared + OneBlockLayout::shared);
  auto* sorted_boxes = reinterpret_cast<Aabb*>(shared + OneBlockLayout::shared);
  __shared__ CellPlan plan;
  if (threadIdx.x == 0) plan = *plan_in;
  __syncthreads();
  // Slots past n sort last: their keys are the largest, and the sort is stable.
  uint32_t key[kOneBlockItems], id[kOneBlockItems];
  for (unsigned k = 0; k < kOneBlockItems; ++k) {
    id[k] = threadIdx.x * kOneBlockItems + k;
    key[k] = id[k] < n ? cell_sweep_key(plan, boxes[id[k]]) : 0xffffffffu;
  }
  OneBlockSort(sort_storage).Sort(key, id);
  for (unsigned k = 0; k < kOneBlockItems; ++k) {
    keys[threadIdx.x * kOneBlockItems + k] = key[k];
    ids[threadIdx.x * kOneBlockItems + k] = id[k];
  }
  __syncthreads();  // the sort's scratch free for the boxes; every key and object in place
  for (uint32_t k = threadIdx.x; k < n; k += kOneBlockThreads) {
    mark_column_starts(k, keys, n, plan, starts);
    sorted_boxes[k] = boxes[ids[k]];
  }
  __syncthreads();
  // A thread per (object, column), as cell_sweep_by_column: the same pairs.
  gpu::WarpBatchedPush<> push(sink);
  for (uint32_t t = threadIdx.x; t < n * uint32_t(kSweepColumns); t += kOneBlockThreads) {
    const uint32_t k = t / kSweepColumns;
    cell_sweep_column(sweep_origin(k, ids, sorted_boxes, plan), int(t % kSweepColumns), keys, ids, sorted_boxes, starts,
                      n, plan, push);
    if (t % kSweepColumns == 0) large_box_pairs(k, ids, sorted_boxes, n, plan, push);
  }
  push.flush();
}

/// The shared memory one_block_cell_sweep takes (about 225 KB), and what the current card gives a
/// block.
constexpr std::size_t kOneBlockSharedBytes = OneBlockLayout::bytes + sizeof(CellPlan);
std::size_t block_shared_bytes() {
  int device = 0, most = 0;
  COLLIDE_CUDA_CHECK(cudaGetDevice(&device));
  COLLIDE_CUDA_CHECK(cudaDeviceGetAttribute(&most, cudaDevAttrMaxSharedMemoryPerBlockOptin, device));
  return std::size_t(most);
}

/// gpu-cell-sweep's tuning. Auto's threads an object's sweep takes: the more threads, the shorter
/// its chains of dependent loads, as long as all of them fit the card at once
/// (docs/decisions/sweep-threads.md).
struct CellSweepPolicy {
  std::size_t warp_while_objects_times = 128;  ///< a warp an object while objects x this <= resident threads
  std::size_t column_while_objects_times = 8;  ///< else a thread a column while objects x this <= resident threads
};                                             ///< else a thread an object
constexpr CellSweepPolicy kCellSweepPolicy{};

/// gpu-cell-sweep's own options, resolved.
struct CellSweepOptions {
  int sweep_axis = -1;
  bool large_apart = true;
  int sweep_threads = 0;  ///< 1, kSweepColumns or 32; 0: auto (CellSweepPolicy)
  bool one_block = false;
};

class GpuCellSweep final : public gpu::KeySortPhase {
 public:
  GpuCellSweep(const StrategyOptions& options, const CellSweepOptions& own)
      : KeySortPhase(options, own.sweep_axis), own_(own) {}

 protected:
  void restart(uint32_t objects) override {
    one_block_ = uses_one_block(objects);
    if (one_block_)
      COLLIDE_CUDA_CHECK(cudaFuncSetAttribute(one_block_cell_sweep, cudaFuncAttributeMaxDynamicSharedMemorySize,
                                              int(OneBlockLayout::bytes)));  // above the default 48 KB
    plan_.reserve(1);
    key_plan_.reserve(1);
    // No plan before the first frame: the box kernel leaves the keys to rekey_cells (and
    // reserve_keys waits for this).
    COLLIDE_CUDA_CHECK(cudaMemset(key_plan_.data(), 0, sizeof(CellPlan)));
    reserve_keys(objects, int(cells::key_bits(objects)));
    if (!one_block_) {  // one block keeps its own in shared memory
      starts_.reserve(kColumnStartsSize);
      records_.reserve(std::max<uint32_t>(objects, 1));
    }
  }
  gpu::ExtentTarget extent_target() override {
    gpu::ExtentTarget target{extent_.data(), plan_.data(), sweep_axis_};
    target.large_apart = own_.large_apart;
    target.large = kLargeBoxPolicy;
    if (one_block_) return target;  // it keys the boxes itself
    target.key_plan = key_plan_.data();
    target.keys = keys_.data();
    target.ids = ids_.data();
    return target;
  }
  void order(const Aabb* boxes, uint32_t n) override {
    if (n == 0 || one_block_) return;  // one block orders as it emits
    // Enough threads to fill the card once: in most frames they only read the plan's flag.
    const auto rekey_threads = uint32_t(std::min<std::size_t>(n, resident_threads_));
    launch_dependent_per_item(rekey_threads, rekey_cells, boxes, n, plan_.data(), keys_.data(), ids_.data());
    radix_sort(n);
    launch_dependent_per_item(n, column_starts, keys_.data(), ids_.data(), boxes, n, plan_.data(), starts_.data(),
                              records_.data());
  }
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n == 0) return;
    if (one_block_) {
      gpu::launch_items(kOneBlockThreads, kOneBlockThreads, OneBlockLayout::bytes, stream_, tally_,
                        one_block_cell_sweep, boxes, n, plan_.data(), sink);
      return;
    }
    const int threads = sweep_threads(n);
    if (threads == 32)  // a warp an object
      launch_dependent_per_item(n * 32, cell_sweep_by_warp, keys_.data(), records_.data(), boxes, starts_.data(), n,
                                plan_.data(), sink);
    else if (threads == kSweepColumns)
      launch_dependent_per_item(n * uint32_t(kSweepColumns), cell_sweep_by_column, keys_.data(), records_.data(), boxes,
                                starts_.data(), n, plan_.data(), sink);
    else
      launch_dependent_per_item(n, cell_sweep, keys_.data(), records_.data(), boxes, starts_.data(), n, plan_.data(),
                                sink);
  }

 private:
  int sweep_threads(uint32_t n) const {
    if (own_.sweep_threads) return own_.sweep_threads;
    if (std::size_t(n) * kCellSweepPolicy.warp_while_objects_times <= resident_threads_) return 32;
    return std::size_t(n) * kCellSweepPolicy.column_while_objects_times <= resident_threads_ ? kSweepColumns : 1;
  }

  // One block refuses a frame that does not fit it, or a card that lacks the shared memory.
  bool uses_one_block(uint32_t objects) const {
    if (!own_.one_block) return false;
    const std::size_t card = block_shared_bytes();
    if (objects > kOneBlockObjects)
      throw UnsupportedError("gpu-cell-sweep: --one-block on takes frames of up to " +
                             std::to_string(kOneBlockObjects) + " objects, not " + std::to_string(objects));
    if (card < kOneBlockSharedBytes)
      throw UnsupportedError("gpu-cell-sweep: --one-block on needs " + std::to_string(kOneBlockSharedBytes) +
                             " bytes of shared memory a block; this card gives " + std::to_string(card));
    return true;
  }

  CellSweepOptions own_;
  const std::size_t resident_threads_ = gpu::resident_threads();
  bool one_block_ = false;  // this scene's frames run in one block
  gpu::DeviceBuffer<uint32_t> starts_;
  gpu::DeviceBuffer<SweepRecord> records_;  // records_[k]: the box of ids_[k], made by order
  gpu::DeviceBuffer<CellPlan> plan_;        // the plan of this frame's keys, made by the extent's reduction
  gpu::DeviceBuffer<CellPlan> key_plan_;    // the plan of the next frame's keys (ExtentTarget::key_plan)
};

}  // namespace

OptionSchema gpu_cell_sweep_options() {
  static_assert(kSweepColumns == 5, "the choices name a thread a column");
  return {sweep_axis_option(),
          large_boxes_option(),
          {.name = "sweep-threads",
           .help = "gpu-cell-sweep: threads an object's sweep takes: 1 (its five columns in turn), 5 (a column each), "
                   "32 (a warp, its lanes along each column) or 0 (auto: by the frame's size against the card's "
                   "resident threads)",
           .default_value = "0",
           .choices = {"0", "1", "5", "32"}},
          {.name = "one-block",
           .help = "gpu-cell-sweep: a frame's keys, sort, column starts and sweep in one block, its keys and boxes in "
                   "shared memory (frames of up to " +
                   std::to_string(kOneBlockObjects) +
                   " objects; slower than the several kernels, kept as the comparison)",
           .default_value = "off",
           .choices = {"off", "on"}}};
}

Policy gpu_cell_sweep_policy() {
  return {{"sweep_threads_auto",
           {{"warp_while_objects_times", kCellSweepPolicy.warp_while_objects_times},
            {"column_while_objects_times", kCellSweepPolicy.column_while_objects_times}}},
          {"large_boxes", {{"most", kLargeBoxPolicy.most}, {"least_narrowing", kLargeBoxPolicy.least_narrowing}}},
          {"one_block_threads", kOneBlockThreads},
          {"one_block_objects", kOneBlockObjects}};
}

std::unique_ptr<BroadPhase> make_gpu_cell_sweep(const StrategyOptions& options, const OptionValues& values) {
  const CellSweepOptions own{sweep_axis_of(values), large_boxes_apart(values), int(values.integer("sweep-threads")),
                             values.on("one-block")};
  if (own.one_block && own.sweep_threads != 0)
    throw UnsupportedError(
        "gpu-cell-sweep: --one-block on sweeps with a thread per object and column; --sweep-threads "
        "is for frames of several blocks (leave it 0 or --one-block off)");
  gpu::require_device("gpu-cell-sweep");
  return std::make_unique<GpuCellSweep>(options, own);
}

}  // namespace collide
