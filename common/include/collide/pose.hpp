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

/// The map from b's model frame into a's model frame: a^-1 * b, computed in double.
Affine<double> relative_affine(const Pose& a, const Pose& b);

/// The row-major 4x4 matrix of a pose (inverse of make_pose).
void pose_matrix(const Pose& pose, double (&m)[16]);

}  // namespace collide
