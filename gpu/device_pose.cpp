#include "device_pose.hpp"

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

}  // namespace collide::gpu
