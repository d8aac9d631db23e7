#pragma once
// What GPU strategies keep on the device: per-object mesh ids and per-mesh bounding data, uploaded
// once; each frame the poses go up through pinned memory and every box is computed on the device,
// with the same host/device functions as the CPU, so the boxes are identical bit for bit.
#include <span>

#include "collide/bounds.hpp"
#include "collide/pose.hpp"
#include "frame_extent.cuh"
#include "gpu/device_memory.cuh"
#include "gpu/device_pose.hpp"
#include "gpu/frame_graph.cuh"

namespace collide::gpu {

/// A frame's poses on the device: the broad phase's, which a GPU narrow phase reads too, or a
/// narrow phase's own when its candidates come from the host. Poses in memory registered with the
/// device (a replay's, PinnedPoses) go up as they are and are rewritten for the device there; a
/// replay's next frame then goes up on a stream of its own while this frame is detected (prefetch).
/// Other poses are staged into pinned memory in slices, each slice's upload under way while the
/// next is staged, so that a large frame costs about the slower of the two, not their sum; staged
/// in the form `upload` says (--pose-upload), a rigid one rebuilt into data() on the device. A
/// replay held in that rigid form as well (PinnedPoses) goes up in it as it is, and its next frame
/// ahead, as registered poses do.
class DevicePoses {
 public:
  /// `registered_path`: poses in registered memory go up as they are (--upload-ahead); without it
  /// every frame is staged, and no frame asks the runtime where its poses lie.
  DevicePoses(uint32_t objects, bool registered_path, PoseUpload upload = PoseUpload::Affine);
  /// Waits for an upload ahead under way (it writes this object's buffers).
  ~DevicePoses();
  DevicePoses(const DevicePoses&) = delete;
  DevicePoses& operator=(const DevicePoses&) = delete;
  /// Queues the poses' upload on `stream`, timed there: `rigid`, where not null, is the same frame in
  /// this object's rigid form, in page-locked memory, and goes up as it is; else the poses are staged
  /// first where they are not in registered memory (the previous frame's upload has finished: every
  /// frame ends with a synchronization).
  void stage_and_upload(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally,
                        const void* rigid = nullptr);
  /// Where `poses` are those the last prefetch() took: queues on `stream` the wait for their upload
  /// and their rewriting into data(), and returns true. Otherwise queues nothing and returns false.
  /// Either way that prefetch is spent.
  bool take_prefetched(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally);
  /// Where `next` (the poses of the frame to come, which the caller keeps unchanged until then) lies
  /// in registered memory, or `next_rigid` holds it in this object's rigid form (as
  /// stage_and_upload's `rigid`), queues its upload on a stream of its own, behind nothing of this
  /// frame; else does nothing (staging it on another thread while this frame's host work runs was
  /// slower than staging it in its own frame: docs/decisions/upload-ahead.md).
  void prefetch(std::span<const Pose> next, const void* next_rigid = nullptr);
  /// The frame's poses came from the device itself: no upload to time.
  void skip_upload() { last_upload_ = nullptr; }
  /// The bus seconds of the upload whose poses the last frame used, once that frame completed (0
  /// where none crossed).
  double upload_seconds() const { return last_upload_ ? last_upload_->seconds() : 0; }
  /// Host seconds spent staging the last frame's poses (0 where they needed none).
  double stage_seconds() const { return stage_seconds_; }
  const DevicePose* data() const { return poses_.data(); }

 private:
  /// Stages `poses` into staged_ (or, in a rigid form, into the rigid buffers) and uploads them on
  /// `stream`, slice after slice. Returns the operations queued and sets rigid_objects_: how many
  /// poses, from the first, went up rigid (a slice with a pose no rigid form carries goes up affine,
  /// and so do the slices after it).
  std::size_t stage_in_slices(std::span<const Pose> poses, cudaStream_t stream);
  /// Where the last staging sent rigid poses: queues their rebuilding into poses_.
  void rebuild_rigid(cudaStream_t stream, LaunchTally& tally);
  /// Queues the rebuilding into poses_ of the first n rigid poses (this object's form) at `rigid`,
  /// on the device.
  void rebuild_from(const void* rigid, uint32_t n, cudaStream_t stream, LaunchTally& tally);
  /// The device buffer of this object's rigid form, sized for every object: the frame's own, or
  /// the upload ahead's.
  void* rigid_buffer(bool ahead);
  std::size_t rigid_bytes() const { return rigid_pose_bytes(upload_form_); }
  /// Queues the rewriting of `raw` (poses as the host holds them) into poses_.
  void rewrite(const Pose* raw, cudaStream_t stream, LaunchTally& tally);

  /// Whether `poses` are to go up as they are: registered memory, where the registered path is on.
  bool uploads_as_they_are(std::span<const Pose> poses) const;

  uint32_t objects_;
  bool registered_path_;
  PoseUpload upload_form_;
  PinnedBuffer<DevicePose> staged_;
  PinnedBuffer<RigidPose<double>> staged_rigid_;
  PinnedBuffer<RigidPose<float>> staged_rigid_float_;
  DeviceBuffer<RigidPose<double>> rigid_;
  DeviceBuffer<RigidPose<float>> rigid_float_;
  std::size_t rigid_objects_ = 0;
  DeviceBuffer<DevicePose> poses_;
  DeviceBuffer<Pose> raw_;  ///< registered poses as they came up
  EventPair upload_;
  const EventPair* last_upload_ = nullptr;
  double stage_seconds_ = 0;
  // The upload ahead: its own buffer, which the frame that takes it rewrites into poses_ before the
  // next upload ahead may overwrite it, and its own stream.
  DeviceBuffer<Pose> ahead_raw_;
  DeviceBuffer<RigidPose<double>> ahead_rigid_;
  DeviceBuffer<RigidPose<float>> ahead_rigid_float_;
  bool ahead_is_rigid_ = false;  ///< the pending upload ahead carries the rigid form
  Stream ahead_stream_;
  Event ahead_uploaded_, ahead_rewritten_;
  EventPair ahead_upload_[2];          ///< in turn: the last frame's stays readable while the next one's goes up
  int ahead_slot_ = 0;                 ///< the pending upload ahead's
  std::span<const Pose> ahead_poses_;  ///< what the pending upload ahead carries (empty: none)
};

class DeviceScene {
 public:
  /// `registered_path`, `upload`: as DevicePoses'.
  DeviceScene(const SceneGeometry& geometry, BoundsKind kind, bool registered_path = false,
              PoseUpload upload = PoseUpload::Affine);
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
