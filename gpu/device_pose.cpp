#include "device_pose.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>

namespace collide::gpu {

void stage_poses(std::span<const Pose> poses, DevicePose* out) {
  const auto n = static_cast<std::int64_t>(poses.size());
  // The earlier CUDA port's largest frame already repays waking the team
  // (docs/decisions/pose-staging.md).
#pragma omp parallel for schedule(static) if (n >= 2048)
  for (std::int64_t i = 0; i < n; ++i) {
    const Pose& p = poses[std::size_t(i)];
    out[i] = {p.affine, p.stretch, p.similarity ? p.scale : 0.0};
  }
}

template <class T>
bool stage_rigid_poses(std::span<const Pose> poses, RigidPose<T>* out) {
  const auto n = static_cast<std::int64_t>(poses.size());
  bool all_rigid = true;
#pragma omp parallel for schedule(static) if (n >= 2048) reduction(&& : all_rigid)
  for (std::int64_t i = 0; i < n; ++i) {
    const Pose& p = poses[std::size_t(i)];
    if (!p.similarity || !(p.scale > 0)) {
      all_rigid = false;
      continue;
    }
    Eigen::Matrix3d rotation;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) rotation(r, c) = p.affine.linear.row[r][c] / p.scale;
    // A mirror image is a similarity too, but no quaternion turns it.
    if (!(rotation.determinant() > 0)) {
      all_rigid = false;
      continue;
    }
    const Eigen::Quaterniond q(rotation);
    out[i] = {{T(q.w()), T(q.x()), T(q.y()), T(q.z())},
              {T(p.affine.translation.x), T(p.affine.translation.y), T(p.affine.translation.z)},
              T(p.scale)};
  }
  return all_rigid;
}

template bool stage_rigid_poses(std::span<const Pose>, RigidPose<double>*);
template bool stage_rigid_poses(std::span<const Pose>, RigidPose<float>*);

namespace {

// The device's poses of `slice` sent in the rigid form T, into `out`; false where one has none.
template <class T>
bool rebuilt_rigid(std::span<const Pose> slice, DevicePose* out) {
  std::vector<RigidPose<T>> rigid(slice.size());
  if (!stage_rigid_poses(slice, rigid.data())) return false;
  for (std::size_t i = 0; i < slice.size(); ++i) out[i] = device_pose_of(rigid[i]);
  return true;
}

}  // namespace

std::vector<DevicePose> device_poses_of(std::span<const Pose> poses, PoseUpload upload) {
  std::vector<DevicePose> out(poses.size());
  bool still_rigid = upload != PoseUpload::Affine;
  for (std::size_t first = 0; first < poses.size(); first += kPoseSlice) {
    const auto slice = poses.subspan(first, std::min(kPoseSlice, poses.size() - first));
    if (still_rigid)
      still_rigid = upload == PoseUpload::Rigid ? rebuilt_rigid<double>(slice, out.data() + first)
                                                : rebuilt_rigid<float>(slice, out.data() + first);
    if (!still_rigid) stage_poses(slice, out.data() + first);
  }
  return out;
}

}  // namespace collide::gpu
