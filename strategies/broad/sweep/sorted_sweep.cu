#include "strategies/broad/gpu_broad_phase.cuh"
#include "sweep_keys.cuh"

namespace collide::gpu {
namespace {

// Every thread works the sweep axis out from the same reduced sums (sweep_axis), which costs less
// than a kernel launch that would store it.
__global__ void object_order_keys(const Aabb* boxes, uint32_t n, const ReducedExtent* extent, int fixed, uint32_t* keys,
                                  uint32_t* ids) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) {
    keys[i] = sweep_key(boxes[i].lo[sweep_axis(*extent, n, fixed)]);
    ids[i] = i;
  }
}

__global__ void previous_order_keys(const Aabb* boxes, uint32_t n, const ReducedExtent* extent, int fixed,
                                    const uint32_t* ids, uint32_t* keys) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) keys[k] = sweep_key(boxes[ids[k]].lo[sweep_axis(*extent, n, fixed)]);
}

// One thread per sorted position scans forward while the next minimum is not beyond its maximum,
// with the full 3-D test; each pair is found once, by its earlier member in the sorted order.
__global__ void sweep(const uint32_t* keys, const uint32_t* ids, const Aabb* boxes, uint32_t n,
                      const ReducedExtent* extent, int fixed, PairSink sink) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  WarpBatchedPush<> push(sink);
  if (k < n) {
    const uint32_t a = ids[k];
    const Aabb box = boxes[a];
    const double hi = box.hi[sweep_axis(*extent, n, fixed)];
    for (uint32_t m = k + 1; m < n && double(key_value(keys[m])) <= hi; ++m) {
      const uint32_t b = ids[m];
      if (overlaps(box, boxes[b])) push(canonical_pair(a, b));
    }
  }
  push.flush();
}

}  // namespace

void SortedSweep::restart(uint32_t objects) { reserve_keys(objects); }

void SortedSweep::order(const Aabb* boxes, uint32_t n) {
  if (n == 0) return;
  sort(boxes, n);
}

void SortedSweep::emit(const Aabb* boxes, uint32_t n, PairSink sink) {
  if (n == 0) return;
  launch_per_item(n, sweep, keys_.data(), ids_.data(), boxes, n, extent_.data(), sweep_axis_, sink);
}

void SortedSweep::keys_in_object_order(const Aabb* boxes, uint32_t n) {
  launch_per_item(n, object_order_keys, boxes, n, extent_.data(), sweep_axis_, keys_.data(), ids_.data());
}

void SortedSweep::keys_in_previous_order(const Aabb* boxes, uint32_t n) {
  launch_per_item(n, previous_order_keys, boxes, n, extent_.data(), sweep_axis_, ids_.data(), keys_.data());
}

}  // namespace collide::gpu
