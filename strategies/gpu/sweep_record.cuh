#pragma once
// What gpu-cell-sweep's walks read of a box: a 32-byte record, written by the box kernel (keyed by
// the plan of the frame before, frame_extent.cuh) or by the sweep's rekey kernel, and gathered
// into sorted order after the sort.
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/cell_sweep.hpp"

namespace collide::gpu {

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
  for (int k = 0; k < 3; ++k) {
    // The offsets rounded to nearest in double are monotone in the bounds; rounding down the
    // minima and up the maxima keeps every overlap of the doubles.
    r.lo[k] = __double2float_rd(b.lo[k] - p.origin[k]);
    r.hi[k] = __double2float_ru(b.hi[k] - p.origin[k]);
  }
  r.id = id;
  r.key = key;
  return r;
}

__device__ __forceinline__ void store_record(SweepRecord* to, const SweepRecord& r) {
  const auto* words = reinterpret_cast<const uint4*>(&r);
  auto* out = reinterpret_cast<uint4*>(to);
  out[0] = words[0];
  out[1] = words[1];
}

__device__ __forceinline__ SweepRecord load_record(const SweepRecord* from) {
  SweepRecord r;
  const auto* in = reinterpret_cast<const uint4*>(from);
  auto* words = reinterpret_cast<uint4*>(&r);
  words[0] = __ldg(in);
  words[1] = __ldg(in + 1);
  return r;
}

}  // namespace collide::gpu
