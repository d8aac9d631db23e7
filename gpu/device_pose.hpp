#pragma once
// A pose as the device reads it, and its staging from the scene's poses: plain C++, so that the
// staging compiles with the host compiler and its OpenMP.
#include <span>

#include "collide/scene.hpp"

namespace collide::gpu {

struct DevicePose {
  Affine<double> affine;
  double stretch;  ///< largest singular value of the linear part (boxes)
  double scale;    ///< the uniform scale, or 0 where the pose is no similarity (narrow phases)
};

/// Writes poses[i] as out[i]. A million poses are 112 MB a frame, more than one core writes in a
/// frame's time, so frames of thousands of poses and more are staged by every core.
void stage_poses(std::span<const Pose> poses, DevicePose* out);

}  // namespace collide::gpu
