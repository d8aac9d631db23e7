#pragma once
// Bottom-up merge sort of (key, id) pairs, one kernel launch per level of run width 1, 2, 4, ...
// The two merge strategies differ only in how a level is split among threads.
#include <cstdint>

#include "strategies/broad/gpu_broad_phase.cuh"

namespace collide::gpu {

/// Merges sorted runs a (length la) and b (length lb) from output position `begin` to `end`,
/// starting at the merge-path split of diagonal `begin`; ties take a first, so the sort is stable.
__device__ inline void merge_range(const uint32_t* ka, const uint32_t* ia, uint32_t la, const uint32_t* kb,
                                   const uint32_t* ib, uint32_t lb, uint32_t begin, uint32_t end, uint32_t* ko,
                                   uint32_t* io) {
  uint32_t lo = begin > lb ? begin - lb : 0, hi = begin < la ? begin : la;
  while (lo < hi) {  // the merge path: how many of the first `begin` outputs come from a
    const uint32_t mid = (lo + hi) / 2;
    if (ka[mid] <= kb[begin - 1 - mid]) lo = mid + 1;
    else hi = mid;
  }
  uint32_t i = lo, j = begin - lo;
  for (uint32_t out = begin; out < end; ++out) {
    if (i < la && (j >= lb || ka[i] <= kb[j])) {
      ko[out] = ka[i];
      io[out] = ia[i++];
    } else {
      ko[out] = kb[j];
      io[out] = ib[j++];
    }
  }
}

__device__ __forceinline__ uint64_t min_u64(uint64_t a, uint64_t b) { return a < b ? a : b; }

/// One level: threads take `chunk` outputs each of a run pair (a chunk of 0 means the whole pair).
__global__ inline void merge_level(const uint32_t* keys, const uint32_t* ids, uint32_t n, uint32_t width,
                                   uint32_t chunk, uint32_t* keys_out, uint32_t* ids_out) {
  const uint64_t pair_span = 2ull * width;
  const uint64_t chunks_per_pair = chunk ? (pair_span + chunk - 1) / chunk : 1;
  const uint64_t t = uint64_t(blockIdx.x) * blockDim.x + threadIdx.x;
  const uint64_t pair = t / chunks_per_pair, piece = t % chunks_per_pair;
  const uint64_t start = pair * pair_span;
  if (start >= n) return;
  const uint32_t la = uint32_t(min_u64(width, n - start));
  const uint32_t lb = uint32_t(min_u64(width, n - start - la));
  const uint32_t total = la + lb;
  const uint32_t begin = chunk ? uint32_t(min_u64(piece * chunk, total)) : 0;
  const uint32_t end = chunk ? uint32_t(min_u64(begin + uint64_t(chunk), total)) : total;
  if (begin >= end) return;
  merge_range(keys + start, ids + start, la, keys + start + la, ids + start + la, lb, begin, end, keys_out + start,
              ids_out + start);
}

/// The two merge strategies: bottom-up merge sort of the sweep keys, one launch per level of run
/// width 1, 2, 4, ..., each thread writing `chunk` outputs (0: a whole pair of runs), then the sweep.
class MergeSortSweep final : public SortedSweep {
 public:
  MergeSortSweep(const StrategyOptions& options, int sweep_axis, uint32_t chunk)
      : SortedSweep(options, sweep_axis), chunk_(chunk) {}

 protected:
  void sort(const Aabb* boxes, uint32_t n) override {
    keys_in_object_order(boxes, n);
    for (uint32_t width = 1; width < n; width *= 2) {
      const uint64_t pair_span = 2ull * width, pairs = (uint64_t(n) + pair_span - 1) / pair_span;
      const uint64_t threads = chunk_ ? pairs * ((pair_span + chunk_ - 1) / chunk_) : pairs;
      launch_per_item(uint32_t(threads), merge_level, keys_.data(), ids_.data(), n, width, chunk_, keys_alt_.data(),
                      ids_alt_.data());
      keys_.swap(keys_alt_);  // levels alternate; the result ends in keys_ and ids_
      ids_.swap(ids_alt_);
    }
  }

 private:
  uint32_t chunk_;
};

}  // namespace collide::gpu
