#pragma once
// What GPU strategies keep on the device: per-object mesh ids and per-mesh bounding data, uploaded
// once; each frame the poses go up through pinned memory and every box is computed on the device,
// with the same host/device functions as the CPU, so the boxes are identical bit for bit.
#include <span>

#include "collide/bounds.hpp"
#include "device_memory.cuh"

namespace collide::gpu {

struct DevicePose {
  Affine<double> affine;
  double stretch;
};

class DeviceScene {
 public:
  DeviceScene(const SceneGeometry& geometry, BoundsKind kind);
  /// Queues this frame's pose upload and box computation on `stream`.
  void update(std::span<const Pose> poses, cudaStream_t stream, int block_size);
  const Aabb* boxes() const { return boxes_.data(); }
  uint32_t objects() const { return objects_; }

 private:
  BoundsKind kind_;
  uint32_t objects_;
  DeviceBuffer<uint32_t> object_mesh_;
  DeviceBuffer<MeshSphere> spheres_;
  DeviceBuffer<Triangle<double>> triangles_;  // every mesh, back to back (tight boxes only)
  DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
  PinnedBuffer<DevicePose> staged_;
  DeviceBuffer<DevicePose> poses_;
  DeviceBuffer<Aabb> boxes_;
};

}  // namespace collide::gpu
