#pragma once
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "collide/scene.hpp"

namespace collide {

/// How the poses of a frame replayed from the host cross the bus to a GPU phase (--pose-upload): as
/// the device reads them (affine, 112 bytes a pose), or, where every pose of the frame is a turning
/// similarity, as what it is, a quaternion, a translation and a scale, rebuilt on the device: in
/// double (rigid, 64 bytes: the rotation rounded once more) or in float (rigid-float, 32 bytes: the
/// rotation and the translation rounded to float). A frame with another pose goes up affine.
enum class PoseUpload : uint8_t { Affine, Rigid, RigidFloat };

inline std::string_view to_string(PoseUpload upload) {
  return upload == PoseUpload::Affine ? "affine" : upload == PoseUpload::Rigid ? "rigid" : "rigid-float";
}
inline std::optional<PoseUpload> parse_pose_upload(std::string_view name) {
  for (PoseUpload u : {PoseUpload::Affine, PoseUpload::Rigid, PoseUpload::RigidFloat})
    if (to_string(u) == name) return u;
  return std::nullopt;
}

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
