#pragma once
// Plain-old-data vectors and matrices for geometry that host and device share. Eigen stays on the
// host side (OBB fitting, pose analysis); these types are trivially copyable into device arrays.
#include <cmath>

#include "collide/hd.hpp"

namespace collide {

template <class T>
struct Vec3 {
  T x, y, z;
  COLLIDE_HD_INLINE T operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
  COLLIDE_HD_INLINE T& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
};

template <class T>
COLLIDE_HD_INLINE Vec3<T> operator+(Vec3<T> a, Vec3<T> b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> operator-(Vec3<T> a, Vec3<T> b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> operator-(Vec3<T> a) {
  return {-a.x, -a.y, -a.z};
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> operator*(T s, Vec3<T> a) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> operator*(Vec3<T> a, T s) {
  return {s * a.x, s * a.y, s * a.z};
}
template <class T>
COLLIDE_HD_INLINE bool operator==(Vec3<T> a, Vec3<T> b) {
  return a.x == b.x && a.y == b.y && a.z == b.z;
}

template <class T>
COLLIDE_HD_INLINE T dot(Vec3<T> a, Vec3<T> b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> cross(Vec3<T> a, Vec3<T> b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
COLLIDE_HD_INLINE Vec3<T> abs(Vec3<T> a) {
  return {std::fabs(a.x), std::fabs(a.y), std::fabs(a.z)};
}
template <class T>
COLLIDE_HD_INLINE bool is_zero(Vec3<T> a) {
  return a.x == T(0) && a.y == T(0) && a.z == T(0);
}
template <class T>
COLLIDE_HD_INLINE T max_abs(Vec3<T> a) {
  return std::fmax(std::fabs(a.x), std::fmax(std::fabs(a.y), std::fabs(a.z)));
}
template <class T>
COLLIDE_HD_INLINE T max_component(Vec3<T> a) {
  return std::fmax(a.x, std::fmax(a.y, a.z));
}
template <class U, class T>
COLLIDE_HD_INLINE Vec3<U> cast(Vec3<T> a) {
  return {U(a.x), U(a.y), U(a.z)};
}

// Row-major 3x3 matrix.
template <class T>
struct Mat3 {
  Vec3<T> row[3];
  COLLIDE_HD_INLINE T operator()(int r, int c) const { return row[r][c]; }
  COLLIDE_HD_INLINE Vec3<T> column(int c) const { return {row[0][c], row[1][c], row[2][c]}; }
  COLLIDE_HD_INLINE static Mat3 identity() { return {{{T(1), T(0), T(0)}, {T(0), T(1), T(0)}, {T(0), T(0), T(1)}}}; }
};

template <class T>
COLLIDE_HD_INLINE Vec3<T> operator*(const Mat3<T>& m, Vec3<T> v) {
  return {dot(m.row[0], v), dot(m.row[1], v), dot(m.row[2], v)};
}

// m^T v without forming the transpose.
template <class T>
COLLIDE_HD_INLINE Vec3<T> transpose_mul(const Mat3<T>& m, Vec3<T> v) {
  return m.row[0] * v.x + m.row[1] * v.y + m.row[2] * v.z;
}

template <class T>
COLLIDE_HD_INLINE Mat3<T> operator*(const Mat3<T>& a, const Mat3<T>& b) {
  Mat3<T> r;
  for (int i = 0; i < 3; ++i) r.row[i] = transpose_mul(b, a.row[i]);
  return r;
}

template <class T>
COLLIDE_HD_INLINE Mat3<T> transpose(const Mat3<T>& m) {
  return {{m.column(0), m.column(1), m.column(2)}};
}

template <class T>
COLLIDE_HD_INLINE Mat3<T> operator*(T s, const Mat3<T>& m) {
  return {{s * m.row[0], s * m.row[1], s * m.row[2]}};
}

template <class U, class T>
COLLIDE_HD_INLINE Mat3<U> cast(const Mat3<T>& m) {
  return {{cast<U>(m.row[0]), cast<U>(m.row[1]), cast<U>(m.row[2])}};
}

/// The inverse through the adjugate (cofactors over the determinant): the same rounding on host
/// and device, unlike a library inverse that exists on one side only. The caller ensures det != 0.
template <class T>
COLLIDE_HD_INLINE Mat3<T> inverse(const Mat3<T>& m) {
  // The inverse's columns are the cross products of pairs of m's rows, over the determinant.
  const Vec3<T> c0 = cross(m.row[1], m.row[2]), c1 = cross(m.row[2], m.row[0]), c2 = cross(m.row[0], m.row[1]);
  const T det = dot(m.row[0], c0);
  return (T(1) / det) * transpose(Mat3<T>{{c0, c1, c2}});
}

template <class T>
struct Triangle {
  Vec3<T> v[3];
};

template <class U, class T>
COLLIDE_HD_INLINE Triangle<U> cast(const Triangle<T>& t) {
  return {{cast<U>(t.v[0]), cast<U>(t.v[1]), cast<U>(t.v[2])}};
}

// p' = linear * p + translation: the pose of an object, or one object's pose seen from another.
template <class T>
struct Affine {
  Mat3<T> linear;
  Vec3<T> translation;
  COLLIDE_HD_INLINE Vec3<T> apply(Vec3<T> p) const { return linear * p + translation; }
  COLLIDE_HD_INLINE Triangle<T> apply(const Triangle<T>& t) const {
    return {{apply(t.v[0]), apply(t.v[1]), apply(t.v[2])}};
  }
};

template <class U, class T>
COLLIDE_HD_INLINE Affine<U> cast(const Affine<T>& a) {
  return {cast<U>(a.linear), cast<U>(a.translation)};
}

}  // namespace collide
