#pragma once
#include <optional>
#include <string>

#include "collide/scene.hpp"

namespace collide {

/// Builds a pose from a row-major 4x4 matrix applied to column vectors. On a matrix that is no
/// invertible affine map, returns nothing and says why in `why`.
std::optional<Pose> make_pose(const double (&m)[16], std::string& why);

/// A pose from rotation (row-major 3x3), uniform scale and translation; never fails for a rotation.
Pose make_similarity_pose(const Mat3<double>& rotation, double scale, Vec3<double> translation);

/// The map from b's model frame into a's model frame: a^-1 * b, computed in double, the same on
/// host and device. `a_scale` is a's uniform scale, or 0 where a is no similarity.
COLLIDE_HD_INLINE Affine<double> relative_affine(const Affine<double>& a, double a_scale, const Affine<double>& b) {
  // (s R)^-1 = R^T / s = (s R)^T / s^2, without a general inverse's rounding.
  const Mat3<double> a_inverse = a_scale != 0 ? (1.0 / (a_scale * a_scale)) * transpose(a.linear) : inverse(a.linear);
  return {a_inverse * b.linear, a_inverse * (b.translation - a.translation)};
}

inline Affine<double> relative_affine(const Pose& a, const Pose& b) {
  return relative_affine(a.affine, a.similarity ? a.scale : 0.0, b.affine);
}

/// The row-major 4x4 matrix of a pose (inverse of make_pose).
void pose_matrix(const Pose& pose, double (&m)[16]);

}  // namespace collide
