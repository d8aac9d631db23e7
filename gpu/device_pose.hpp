#pragma once
// A pose as the device reads it, and its staging from the scene's poses: plain C++, so that the
// staging compiles with the host compiler and its OpenMP.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "collide/pose.hpp"

namespace collide::gpu {

struct DevicePose {
  Affine<double> affine;
  double stretch;  ///< largest singular value of the linear part (boxes)
  double scale;    ///< the uniform scale, or 0 where the pose is no similarity (narrow phases)
};

/// Writes poses[i] as out[i]. A million poses are 112 MB a frame, more than one core writes in a
/// frame's time, so frames of thousands of poses and more are staged by every core.
void stage_poses(std::span<const Pose> poses, DevicePose* out);

/// A similarity pose as what it is: a rotation (a quaternion w, x, y, z, unit up to rounding), a
/// translation and a uniform scale; 64 bytes in double, 32 in float, against DevicePose's 112.
template <class T>
struct RigidPose {
  T rotation[4];
  T translation[3];
  T scale;
};

/// The device's pose of a rigid one, computed in double (the quaternion normalized on the way), the
/// same bit for bit on host and device.
template <class T>
COLLIDE_HD_INLINE DevicePose device_pose_of(const RigidPose<T>& r) {
  const double w = r.rotation[0], x = r.rotation[1], y = r.rotation[2], z = r.rotation[3];
  const double s = 2.0 / (w * w + x * x + y * y + z * z);
  const Mat3<double> rotation{{{1 - s * (y * y + z * z), s * (x * y - w * z), s * (x * z + w * y)},
                               {s * (x * y + w * z), 1 - s * (x * x + z * z), s * (y * z - w * x)},
                               {s * (x * z - w * y), s * (y * z + w * x), 1 - s * (x * x + y * y)}}};
  const double scale = r.scale;
  return {
      {scale * rotation, {double(r.translation[0]), double(r.translation[1]), double(r.translation[2])}}, scale, scale};
}

/// Writes poses[i] as out[i] (by every core, as stage_poses) and returns true where every pose is a
/// similarity that turns (no mirror image); returns false, out unspecified, where one is not (a
/// rigid form cannot carry it).
template <class T>
bool stage_rigid_poses(std::span<const Pose> poses, RigidPose<T>* out);
extern template bool stage_rigid_poses(std::span<const Pose>, RigidPose<double>*);
extern template bool stage_rigid_poses(std::span<const Pose>, RigidPose<float>*);

/// The bytes of one pose in a rigid form (PoseUpload::Rigid or RigidFloat).
constexpr std::size_t rigid_pose_bytes(PoseUpload form) {
  return form == PoseUpload::Rigid ? sizeof(RigidPose<double>) : sizeof(RigidPose<float>);
}

/// A large frame's poses are staged and uploaded in slices of this many (DevicePoses).
inline constexpr std::size_t kPoseSlice = std::size_t(1) << 16;

/// The poses a GPU phase reads once `poses` went up in the form `upload`: slice after slice, rigid
/// until a slice with a pose that no rigid form carries, affine from that slice on. The host's
/// account of DevicePoses' staging, for its tests and the error of a form.
std::vector<DevicePose> device_poses_of(std::span<const Pose> poses, PoseUpload upload);

}  // namespace collide::gpu
