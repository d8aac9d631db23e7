#pragma once
// What GPU strategies keep on the device: per-object mesh ids and per-mesh bounding data, uploaded
// once; each frame the poses go up through pinned memory and every box is computed on the device,
// with the same host/device functions as the CPU, so the boxes are identical bit for bit.
#include <future>
#include <span>

#include "collide/bounds.hpp"
#include "frame_extent.cuh"
#include "gpu/device_memory.cuh"
#include "gpu/device_pose.hpp"
#include "gpu/frame_graph.cuh"

namespace collide::gpu {

/// A frame's poses, staged in pinned memory and uploaded: the broad phase's, which a GPU narrow
/// phase reads too, or a narrow phase's own when its candidates come from the host. A large frame
/// goes in slices, each slice's upload under way while the next is staged, so that it costs about
/// the slower of the two rather than their sum. A replay's next frame may go up ahead (prefetch),
/// while this frame is detected.
class DevicePoses {
 public:
  explicit DevicePoses(uint32_t objects);
  /// Waits for a prefetch under way: its thread and copies use this object's buffers.
  ~DevicePoses();
  DevicePoses(const DevicePoses&) = delete;
  DevicePoses& operator=(const DevicePoses&) = delete;
  /// Stages the poses and queues their upload on `stream` (the previous frame's upload has
  /// finished: every frame ends with a synchronization); the upload is timed on `stream`.
  void stage_and_upload(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally);
  /// Where `poses` are those the last prefetch() was given: queues on `stream` the wait for their
  /// upload and their copy into data(), and returns true. Otherwise queues nothing and returns
  /// false. Either way that prefetch is spent.
  bool take_prefetched(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally);
  /// Starts staging and uploading `next` (the poses of the frame to come, which the caller keeps
  /// unchanged until then) on a host thread and a stream of their own, while this frame is detected.
  void prefetch(std::span<const Pose> next);
  /// The frame's poses came from the device itself: no upload to time.
  void skip_upload() { last_upload_ = nullptr; }
  /// The bus seconds of the upload whose poses the last frame used, once that frame completed (0
  /// where none crossed).
  double upload_seconds() const { return last_upload_ ? last_upload_->seconds() : 0; }
  /// Host seconds spent staging poses in the last stage_and_upload or prefetch.
  double stage_seconds() const { return stage_seconds_; }
  const DevicePose* data() const { return poses_.data(); }

 private:
  /// Stages `poses` into `staged` and uploads them to `device` on `stream`, slice after slice.
  /// Returns the operations queued.
  std::size_t stage_in_slices(std::span<const Pose> poses, DevicePose* staged, DevicePose* device, cudaStream_t stream);
  void finish_prefetch();

  uint32_t objects_;
  PinnedBuffer<DevicePose> staged_;
  DeviceBuffer<DevicePose> poses_;
  EventPair upload_;
  const EventPair* last_upload_ = nullptr;
  double stage_seconds_ = 0;
  // The prefetch: two pinned slots taken in turn (a slot is staged again only once its last upload
  // has finished), one device buffer that each taken frame copies out of before the next upload
  // overwrites it, and their own stream and host thread.
  PinnedBuffer<DevicePose> ahead_staged_[2];
  EventPair ahead_upload_[2];
  DeviceBuffer<DevicePose> ahead_;
  Stream ahead_stream_;
  Event ahead_uploaded_, ahead_copied_;
  int ahead_slot_ = 0;                 ///< the slot the next prefetch stages into
  int ahead_upload_slot_ = 0;          ///< the slot the pending prefetch staged into
  std::span<const Pose> ahead_poses_;  ///< what the pending prefetch stages (empty: none pending)
  double ahead_stage_seconds_ = 0;
  HostThread ahead_thread_;
  std::future<void> ahead_work_;  ///< waited for before the buffers it uses go
};

class DeviceScene {
 public:
  DeviceScene(const SceneGeometry& geometry, BoundsKind kind);
  DevicePoses& poses() { return poses_; }
  const DevicePoses& poses() const { return poses_; }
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
