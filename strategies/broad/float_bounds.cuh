#pragma once
// Boxes as float offsets from an origin, rounded outward, for the sweeps and walks that read many
// boxes (gpu-cell-sweep's records, gpu-lbvh's nodes): half the bytes of the double boxes. Floats
// that miss prove the double boxes apart; floats that overlap by more than a float step prove them
// touching; only the rest need the doubles.
#include "collide/bounds.hpp"

namespace collide::gpu {

/// The offsets rounded to nearest in double are monotone in the bounds; rounding down the minima
/// and up the maxima keeps every overlap of the doubles.
__device__ __forceinline__ void outward_offsets(const Aabb& b, const double (&origin)[3], float (&lo)[3],
                                                float (&hi)[3]) {
  for (int k = 0; k < 3; ++k) {
    lo[k] = __double2float_rd(b.lo[k] - origin[k]);
    hi[k] = __double2float_ru(b.hi[k] - origin[k]);
  }
}

/// 32-byte records (a box's float bounds and two words), stored and read as two 16-byte words: one
/// sector each, where a struct's member-wise access would take several.
template <class Record>
__device__ __forceinline__ void store_record(Record* to, const Record& r) {
  static_assert(sizeof(Record) == 32 && alignof(Record) >= 16, "a record is one aligned 32-byte sector");
  const auto* words = reinterpret_cast<const uint4*>(&r);
  auto* out = reinterpret_cast<uint4*>(to);
  out[0] = words[0];
  out[1] = words[1];
}

/// A record written by an earlier kernel, through the read-only cache.
template <class Record>
__device__ __forceinline__ Record load_record(const Record* from) {
  static_assert(sizeof(Record) == 32 && alignof(Record) >= 16, "a record is one aligned 32-byte sector");
  Record r;
  const auto* in = reinterpret_cast<const uint4*>(from);
  auto* words = reinterpret_cast<uint4*>(&r);
  words[0] = __ldg(in);
  words[1] = __ldg(in + 1);
  return r;
}

/// The next float up (finite x; +0 and -0 both give the smallest subnormal).
__device__ __forceinline__ float next_up(float x) {
  if (x == 0.f) return __int_as_float(1);
  const int bits = __float_as_int(x);
  return __int_as_float(x > 0.f ? bits + 1 : bits - 1);
}

/// `A`, `B`: anything with float lo[3] and hi[3] made by outward_offsets from one origin.
template <class A, class B>
__device__ __forceinline__ bool may_overlap(const A& a, const B& b) {
  return a.lo[0] <= b.hi[0] && b.lo[0] <= a.hi[0] && a.lo[1] <= b.hi[1] && b.lo[1] <= a.hi[1] && a.lo[2] <= b.hi[2] &&
         b.lo[2] <= a.hi[2];
}

/// A record's minimum lies below the double offset's next float up, a maximum above the previous
/// float down: where each minimum's next float up lies below the other's maximum, the double
/// offsets are strictly ordered, and so are the bounds they are offsets of.
template <class A, class B>
__device__ __forceinline__ bool surely_overlap(const A& a, const B& b) {
  return next_up(a.lo[0]) < b.hi[0] && next_up(b.lo[0]) < a.hi[0] && next_up(a.lo[1]) < b.hi[1] &&
         next_up(b.lo[1]) < a.hi[1] && next_up(a.lo[2]) < b.hi[2] && next_up(b.lo[2]) < a.hi[2];
}

}  // namespace collide::gpu
