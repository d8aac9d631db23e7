#pragma once
// Oriented bounding boxes and RAPID's 15-axis overlap test, shared by host and device.
#include <cstdint>

#include "collide/vec.hpp"

namespace collide {

template <class T>
struct Obb {
  Mat3<T> axes;    ///< columns: the box axes, in the mesh's model frame
  Vec3<T> center;  ///< in the model frame
  Vec3<T> half;    ///< half extents along the axes
};

/// Box b given in a's box frame: rotation r (columns are b's axes), center t. Returns true when a
/// separating axis exists among the 15 of the OBB test (Gottschalk, Lin, Manocha 1996). |r| is
/// padded by a small constant, as RAPID does, so that near-parallel edge pairs (whose cross
/// product is nearly zero) cannot report a false separation.
template <class T>
COLLIDE_HD bool obb_disjoint(const Mat3<T>& r, Vec3<T> t, Vec3<T> a, Vec3<T> b) {
  const T pad = T(1e-6);
  Mat3<T> ar;
  for (int i = 0; i < 3; ++i) ar.row[i] = abs(r.row[i]) + Vec3<T>{pad, pad, pad};
  // a's three face axes
  for (int i = 0; i < 3; ++i)
    if (std::fabs(t[i]) > a[i] + dot(ar.row[i], b)) return true;
  // b's three face axes
  for (int j = 0; j < 3; ++j)
    if (std::fabs(dot(t, r.column(j))) > b[j] + dot(ar.column(j), a)) return true;
  // the nine edge-edge axes a_i x b_j
  for (int i = 0; i < 3; ++i) {
    const int i1 = (i + 1) % 3, i2 = (i + 2) % 3;
    for (int j = 0; j < 3; ++j) {
      const int j1 = (j + 1) % 3, j2 = (j + 2) % 3;
      const T dist = std::fabs(t[i2] * r(i1, j) - t[i1] * r(i2, j));
      const T ra = a[i1] * ar(i2, j) + a[i2] * ar(i1, j);
      const T rb = b[j1] * ar(i, j2) + b[j2] * ar(i, j1);
      if (dist > ra + rb) return true;
    }
  }
  return false;
}

/// Box nb of mesh B against box na of mesh A, where B's model frame maps into A's by
/// p_A = scale * rotation * p_B + translation (a similarity).
template <class T>
COLLIDE_HD_INLINE bool obb_disjoint(const Obb<T>& na, const Obb<T>& nb, const Mat3<T>& rotation, Vec3<T> translation,
                                    T scale) {
  const Mat3<T> r = transpose(na.axes) * (rotation * nb.axes);
  const Vec3<T> t = transpose_mul(na.axes, scale * (rotation * nb.center) + translation - na.center);
  return obb_disjoint(r, t, na.half, scale * nb.half);
}

}  // namespace collide
