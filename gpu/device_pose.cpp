#include "device_pose.hpp"

#include <cstdint>

namespace collide::gpu {

void stage_poses(std::span<const Pose> poses, DevicePose* out) {
  const auto n = static_cast<std::int64_t>(poses.size());
  // One core took 61 us for 4,096 poses on the H100's host (results/narrow-4096-...-2026-12-14):
  // the earlier CUDA port's largest frame already repays waking the team.
#pragma omp parallel for schedule(static) if (n >= 2048)
  for (std::int64_t i = 0; i < n; ++i) {
    const Pose& p = poses[std::size_t(i)];
    out[i] = {p.affine, p.stretch, p.similarity ? p.scale : 0.0};
  }
}

}  // namespace collide::gpu
