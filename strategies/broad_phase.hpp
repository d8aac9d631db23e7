#pragma once
// The broad-phase interface: from this frame's poses to candidate pairs whose boxes overlap.
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "collide/bounds.hpp"
#include "collide/scene.hpp"

// What cudaEvent_t and cudaStream_t point to: host code names events and streams without the CUDA headers.
struct CUevent_st;
struct CUstream_st;

namespace collide {

namespace gpu {
struct DevicePose;
}

/// What the last frame of a phase cost on a device (GPU strategies; CPU ones have none).
struct DeviceProfile {
  double transfer_seconds = 0;        ///< host to device and back, timed with device events
  double device_seconds = 0;          ///< the device's own work between them (broad: boxes, sort, sweep, pair output)
  std::size_t device_operations = 0;  ///< kernels, copies and memsets the device ran this frame
  std::size_t host_submissions = 0;   ///< calls that queued them (a CUDA graph's launch is one)
  std::size_t sort_passes = 0;        ///< passes of an iterative sort (odd-even transposition; 0: sorted afresh)
  double host_stage_seconds = 0;      ///< the host writing the frame's input into pinned memory (poses, pairs)
  std::size_t host_waits = 0;         ///< synchronizations: the host waiting for the device
  double host_wait_seconds = 0;       ///< the time the host spent blocked in them
  /// The host's work after the frame's first wait, its later waits left out: on the frame's path
  /// (a GPU narrow phase queueing the sort of many hits, copying them into the result).
  double host_tail_seconds = 0;
  /// A timing event after the frame's last device work (GPU narrow phases: the hits' publishing),
  /// where the caller may measure the frame's span on the device from an event of its own; valid
  /// until the phase's next frame.
  CUevent_st* finished = nullptr;
  /// A timing event before the frame's first device work (GPU broad phases: the boxes), the
  /// other end of such a span; valid until the phase's next frame.
  CUevent_st* started = nullptr;
};

/// A frame's candidates left on the device by a GPU broad phase, for a GPU narrow phase to take
/// without a round trip through the host. Valid until the broad phase's next frame.
struct DeviceCandidates {
  const Pair* pairs = nullptr;             ///< device memory
  std::size_t count = 0;
  const gpu::DevicePose* poses = nullptr;  ///< the frame's poses, device memory, one per object
  std::span<const Pose> host_poses;        ///< the same poses on the host (set by the pipeline)
  /// A queued frame's (queue_device_pairs): its pair count, still on the device, and the stream
  /// its work went to, where a narrow phase queues its own behind it (within a frame each phase
  /// waits for the one before anyway: one stream orders them without a wait across streams);
  /// `count` is then the pair buffer's size, which a count beyond it overflowed. Null where
  /// `count` is the frame's count.
  const unsigned long long* pending_count = nullptr;
  CUstream_st* stream = nullptr;
};

/// A frame's poses already on the device, where the motion is integrated there
/// (pipeline/device_motion.hpp): written by device work queued on `stream`, where a broad phase
/// queues its frame behind that work.
struct ResidentPoses {
  const gpu::DevicePose* poses = nullptr;  ///< device memory, one per object; valid for the frame
  CUstream_st* stream = nullptr;
};

class BroadPhase {
 public:
  virtual ~BroadPhase() = default;
  /// Takes the scene's static data before the first frame; calling it again restarts from scratch.
  virtual void prepare(const SceneGeometry& geometry) = 0;
  /// Replaces `out` with this frame's candidates: every pair whose boxes overlap, canonical, each
  /// once, in any order. Frames come in order; a strategy may keep state from the previous one.
  virtual void find_pairs(std::span<const Pose> poses, std::vector<Pair>& out) = 0;
  /// Whether find_device_pairs works (GPU strategies).
  virtual bool keeps_pairs_on_device() const { return false; }
  /// As find_pairs, but the pairs stay on the device and are not copied back.
  virtual DeviceCandidates find_device_pairs(std::span<const Pose> poses);
  /// Whether queue_device_pairs works (GPU strategies).
  virtual bool queues_pairs_on_device() const { return false; }
  /// As find_device_pairs, but without waiting for the count: the frame's device work is queued and
  /// the candidates are pending (DeviceCandidates::pending_count), so that a GPU narrow phase can
  /// queue its own behind it and the frame costs one wait. Once that wait has returned,
  /// finish_queued_pairs must be called before the next frame.
  virtual DeviceCandidates queue_device_pairs(std::span<const Pose> poses);
  /// After the queued frame's work completed: its candidates, with their count. Where they did not
  /// fit the buffer it emits them again into a larger one (waiting for that) and sets
  /// `emitted_again`: what the narrow phase made of the pending candidates is then incomplete.
  virtual DeviceCandidates finish_queued_pairs(bool& emitted_again);
  /// Whether queue_resident_pairs works (GPU strategies).
  virtual bool takes_resident_poses() const { return false; }
  /// As queue_device_pairs, from poses written on the device: none cross the bus, and the
  /// candidates' host_poses stay empty. The next frame's poses may be written once the frame's
  /// wait has returned.
  virtual DeviceCandidates queue_resident_pairs(const ResidentPoses& poses);
  /// The last frame's device profile, where the strategy runs on a device.
  virtual std::optional<DeviceProfile> last_profile() const { return std::nullopt; }
};

/// CPU strategies share the box computation and work on boxes alone.
class BoxBroadPhase : public BroadPhase {
 public:
  explicit BoxBroadPhase(BoundsKind kind) : kind_(kind) {}
  void prepare(const SceneGeometry& geometry) final {
    builder_.emplace(geometry, kind_);
    restart(geometry.object_count());
  }
  void find_pairs(std::span<const Pose> poses, std::vector<Pair>& out) final {
    builder_->build(poses, boxes_);
    out.clear();
    pairs_from_boxes(boxes_, out);
  }

 protected:
  /// Forgets any state kept between frames.
  virtual void restart(std::size_t objects) = 0;
  /// Appends the overlapping pairs of these boxes.
  virtual void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) = 0;

 private:
  BoundsKind kind_;
  std::optional<BoxBuilder> builder_;
  std::vector<Aabb> boxes_;
};

}  // namespace collide
