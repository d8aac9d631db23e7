#pragma once
// What GPU strategies keep on the device: per-object mesh ids and per-mesh bounding data, uploaded
// once; each frame the poses go up through pinned memory and every box is computed on the device,
// with the same host/device functions as the CPU, so the boxes are identical bit for bit.
#include <span>

#include "collide/bounds.hpp"
#include "frame_extent.cuh"
#include "gpu/device_memory.cuh"
#include "gpu/device_pose.hpp"
#include "gpu/frame_graph.cuh"

namespace collide::gpu {

/// A frame's poses, staged in pinned memory and uploaded: the broad phase's, which a GPU narrow
/// phase reads too, or a narrow phase's own when its candidates come from the host.
class DevicePoses {
 public:
  explicit DevicePoses(uint32_t objects) : objects_(objects) {
    staged_.reserve(objects);
    poses_.reserve(objects);
  }
  /// Copies the poses into pinned memory (the previous frame's upload has finished: every frame
  /// ends with a synchronization).
  void stage(std::span<const Pose> poses);
  /// Queues the staged poses' upload.
  void upload(cudaStream_t stream, LaunchTally& tally);
  const DevicePose* data() const { return poses_.data(); }

 private:
  uint32_t objects_;
  PinnedBuffer<DevicePose> staged_;
  DeviceBuffer<DevicePose> poses_;
};

class DeviceScene {
 public:
  DeviceScene(const SceneGeometry& geometry, BoundsKind kind);
  DevicePoses& poses() { return poses_; }
  /// Queues the box computation from the frame's poses on the device: the uploaded ones
  /// (poses().data()) or those a device motion wrote; the boxes' extent into `extent` (an extent
  /// with a plan zeroed before the first frame: each frame's leaves it zeroed); and zeroes
  /// `zeroed_count` (where not null) before any later work of the stream.
  void compute_boxes(cudaStream_t stream, int block_size, LaunchTally& tally, const DevicePose* poses,
                     ExtentTarget extent = {}, unsigned long long* zeroed_count = nullptr);
  const Aabb* boxes() const { return boxes_.data(); }
  uint32_t objects() const { return objects_; }

 private:
  BoundsKind kind_;
  uint32_t objects_;
  DeviceBuffer<uint32_t> object_mesh_;
  DeviceBuffer<MeshSphere> spheres_;
  DeviceBuffer<Triangle<double>> triangles_;  // every mesh, back to back (tight boxes only)
  DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
  DevicePoses poses_;
  DeviceBuffer<Aabb> boxes_;
  int cube_block_size_ = 0;            // the block size cube_resident_blocks_ was worked out for
  uint32_t cube_resident_blocks_ = 0;  // cube_boxes' blocks that the card holds at once
};

}  // namespace collide::gpu
