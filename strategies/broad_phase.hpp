#pragma once
// The broad-phase interface: from this frame's poses to candidate pairs whose boxes overlap, handed
// to the narrow phase as one Candidates value wherever the pairs live (host or device).
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "collide/bounds.hpp"
#include "collide/pose.hpp"
#include "collide/scene.hpp"
#include "collide/unmoved.hpp"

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

/// A frame's poses already on the device, where the motion is integrated there
/// (pipeline/device_motion.hpp): written by device work queued on `stream`, where a broad phase
/// queues its frame behind that work.
struct ResidentPoses {
  const gpu::DevicePose* poses = nullptr;  ///< device memory, one per object; valid for the frame
  CUstream_st* stream = nullptr;
};

/// A frame's poses, wherever they live: on the host, or written on the device by a device motion
/// (then `host` is empty).
struct FramePoses {
  std::span<const Pose> host;
  const ResidentPoses* resident = nullptr;
  /// The next frame's poses, where the caller knows them already (a replay), unchanged until that
  /// frame: a GPU broad phase may upload them while this frame is detected (--upload-ahead).
  std::span<const Pose> next = {};
  /// This frame's and the next one's poses in the rigid form `rigid_form` (collide/pose.hpp), in
  /// page-locked memory, where the caller holds the replay so as well (PinnedPoses; null where
  /// not): a GPU broad phase uploading in that form (--pose-upload) sends them as they are.
  const void* rigid = nullptr;
  const void* next_rigid = nullptr;
  PoseUpload rigid_form = PoseUpload::Affine;
};

/// How a broad phase hands its candidates over. Host: pairs in host memory. Device: pairs left in
/// device memory, their count known. Queued: the frame's device work queued and not waited for, its
/// count still on the device, so that a GPU narrow phase queues its own work behind it and the
/// frame costs one host wait; the broad phase's settle() gives the count once that wait returned.
enum class Handoff { Host, Device, Queued };

/// What a strategy offers (broad) or takes (narrow) beyond host pairs, from its registry entry.
struct Handoffs {
  bool device = false;    ///< candidates in device memory
  bool queued = false;    ///< candidates whose count is pending on the device
  bool resident = false;  ///< broad phases: poses resident on the device (FramePoses::resident)
};

/// The one hand-off between the phases: a frame's candidates and its poses, wherever they live.
/// Valid until the broad phase's next frame.
struct Candidates {
  Handoff where = Handoff::Host;
  std::span<const Pair> host_pairs;    ///< Host
  const Pair* device_pairs = nullptr;  ///< Device and Queued: device memory
  /// Device: the pair count. Queued: the pair buffer's size, which a count beyond it overflowed.
  std::size_t count = 0;
  const unsigned long long* pending_count = nullptr;  ///< Queued: the count, on the device
  CUstream_st* stream = nullptr;                      ///< Queued: where the frame's device work went
  std::span<const Pose> host_poses;                   ///< the frame's poses on the host (empty where resident)
  const gpu::DevicePose* device_poses = nullptr;      ///< the same on the device, where a GPU phase put them
  /// The frame's candidates again, emitted anew after an overflow (settle()): a phase that keeps
  /// state from frame to frame decides them as the same frame, not the next.
  bool repeats_frame = false;
  /// The candidates' number, where it is known on the host (not for Queued).
  std::size_t size() const { return where == Handoff::Host ? host_pairs.size() : count; }
};

class BroadPhase {
 public:
  virtual ~BroadPhase() = default;
  /// Takes the scene's static data before the first frame; calling it again restarts from scratch.
  virtual void prepare(const SceneGeometry& geometry) = 0;
  /// This frame's candidates: every pair whose boxes overlap, canonical, each once, in any order,
  /// handed over as `handoff` asks (one the strategy's registry entry offers; Host always). Frames
  /// come in order; a strategy may keep state from the previous one. Queued: once the frame's wait
  /// has returned, settle() must be called before the next frame.
  virtual Candidates find(const FramePoses& poses, Handoff handoff) = 0;
  /// A queued frame, after its device work completed: its candidates with their count. Where they
  /// did not fit the buffer it emits them again into a larger one (waiting for that) and sets
  /// `emitted_again`: what the narrow phase made of the pending candidates is then incomplete.
  virtual Candidates settle(bool& emitted_again);
  /// The last frame's device profile, where the strategy runs on a device.
  virtual std::optional<DeviceProfile> last_profile() const { return std::nullopt; }

  /// find() from host poses to host pairs, copied into `out`: for callers that keep the pairs.
  void find_pairs(std::span<const Pose> poses, std::vector<Pair>& out);
};

/// A broad phase that hands over host pairs from host poses (every CPU strategy, the peers).
class HostBroadPhase : public BroadPhase {
 public:
  Candidates find(const FramePoses& poses, Handoff handoff) final;

 protected:
  /// Replaces `out` with the frame's candidates.
  virtual void find_host(std::span<const Pose> poses, std::vector<Pair>& out) = 0;

 private:
  std::vector<Pair> pairs_;
};

/// CPU strategies share the box computation and work on boxes alone.
class BoxBroadPhase : public HostBroadPhase {
 public:
  /// `keep_unmoved` (--static): an object whose pose is bit-identical to the previous frame's keeps
  /// its box, which is the box build() would give (the same pose and mesh through the same function).
  /// `threads`: the boxes computed on up to that many (strategies/parallel.hpp), which the strategy's
  /// own work may take too.
  BoxBroadPhase(BoundsKind kind, bool keep_unmoved, int threads = 1)
      : kind_(kind), keep_unmoved_(keep_unmoved), threads_(threads) {}
  void prepare(const SceneGeometry& geometry) final {
    builder_.emplace(geometry, kind_);
    unmoved_.restart();
    boxes_.clear();
    restart(geometry.object_count());
  }

 protected:
  void find_host(std::span<const Pose> poses, std::vector<Pair>& out) final;
  /// Forgets any state kept between frames.
  virtual void restart(std::size_t objects) = 0;
  /// Appends the overlapping pairs of these boxes.
  virtual void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) = 0;
  /// How many of the last frame's boxes were kept from the frame before (--static).
  std::size_t kept_boxes() const { return kept_boxes_; }
  int threads() const { return threads_; }

 private:
  BoundsKind kind_;
  bool keep_unmoved_;
  int threads_;
  std::optional<BoxBuilder> builder_;
  std::vector<Aabb> boxes_;  ///< the last frame's, one an object
  UnmovedObjects unmoved_;
  std::vector<uint8_t> unmoved_marks_;
  std::size_t kept_boxes_ = 0;
};

}  // namespace collide
