#pragma once
// Sweep keys: a box minimum rounded down to float, as an unsigned integer whose order is the
// float order (sign bit flipped for positives, all bits for negatives), so that integer sorts
// (radix, compare-and-swap) order boxes by their minima.
#include <cstdint>

namespace collide::gpu {

__device__ __forceinline__ uint32_t sweep_key(double minimum) {
  const uint32_t u = __float_as_uint(__double2float_rd(minimum));
  return (u & 0x80000000u) ? ~u : (u | 0x80000000u);
}

__device__ __forceinline__ float key_value(uint32_t key) {
  return __uint_as_float((key & 0x80000000u) ? (key & 0x7fffffffu) : ~key);
}

}  // namespace collide::gpu
