#pragma once
// The one leaf test every narrow phase shares, on host and device: triangles of B, moved into A's
// model frame, against triangles of A, stopping at the first contact. Only the walk that picks
// the leaves differs between strategies.
#include <cstdint>

#include "collide/tri_tri.hpp"

namespace collide {

/// One triangle pair, b already in a's frame. A positive `slack` makes it the conservative test
/// (the SAT with that slack, whatever `test`).
template <class T>
COLLIDE_HD_INLINE bool triangle_contact(const Triangle<T>& a, const Triangle<T>& b_moved, TriTest test, T slack) {
  return slack > T(0) ? triangles_intersect_sat(a, b_moved, slack) : triangles_intersect(test, a, b_moved);
}

/// Every triangle pair in order until the first contact (triangle_contact's `slack`).
template <class T>
COLLIDE_HD bool first_contact(const Triangle<T>* a, uint32_t a_count, const Triangle<T>* b, uint32_t b_count,
                              const Affine<T>& b_in_a, TriTest test, uint64_t& triangle_tests, T slack = T(0)) {
  for (uint32_t j = 0; j < b_count; ++j) {
    const Triangle<T> moved = b_in_a.apply(b[j]);
    for (uint32_t i = 0; i < a_count; ++i) {
      ++triangle_tests;
      if (triangle_contact(a[i], moved, test, slack)) return true;
    }
  }
  return false;
}

}  // namespace collide
