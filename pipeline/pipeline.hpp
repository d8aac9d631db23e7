#pragma once
// One frame of detection, broad phase then narrow phase, and the replay of a recorded run.
#include <chrono>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "collide/scene.hpp"
#include "collide/unmoved.hpp"
#include "strategies/registry.hpp"

namespace collide {

struct PipelineConfig {
  std::string broad = "linked-list";
  std::string narrow = "obb-tree";
  StrategyOptions options;
};

struct FrameStats {
  std::size_t candidates = 0;
  double broad_seconds = 0;
  double narrow_seconds = 0;
  std::optional<DeviceProfile> broad_profile;   ///< GPU broad phases: transfers and launches
  std::optional<DeviceProfile> narrow_profile;  ///< GPU narrow phases
  bool pairs_stayed_on_device = false;          ///< a GPU broad phase handed its candidates to a GPU narrow phase
  /// ...and the narrow phase's work was queued behind the broad phase's: one wait for both. The
  /// broad phase's time is then its queueing (and its overflow's, if any); its device work is
  /// inside the narrow phase's wait.
  bool phases_chained = false;
  /// Simulations with the motion on the device: the device's time to apply the previous frame's
  /// response, move the objects and write this frame's poses (0 for the first frame's poses).
  double motion_device_seconds = 0;
  /// ...and the device's span of the frame, from that step's start to the narrow phase's last work:
  /// the phases' device times and the device's gaps between them (0 where not measured).
  double frame_device_seconds = 0;
  /// The pipeline's work on the colliding pairs after the narrow phase returned them (checking
  /// their order, sorting them where they are not; with --static, merging in the answers kept from
  /// last frame and recording this frame's for the next).
  double result_seconds = 0;
  /// --static: the candidates that kept last frame's answer instead of going to the narrow phase
  /// (both objects' poses bit-identical to last frame's; candidates on the host only). The poses'
  /// comparison and the lookups are inside narrow_seconds.
  std::size_t static_pairs = 0;
};

/// --static on, where the candidates come to the host: a candidate whose two objects kept their
/// poses bit for bit, and which was a candidate last frame, keeps last frame's answer. This is exact
/// for every deterministic narrow phase: a pair's answer is a function of the two poses and meshes
/// alone (no state from other pairs or frames), so the same poses give the same answer. Memory:
/// last frame's candidates and colliding pairs, sorted (lookups by binary search).
class StaticPairCache {
 public:
  /// This frame's candidates of two unmoved objects that were candidates last frame take last
  /// frame's answer (the colliding ones appended to `kept_colliding`); the others go to `to_test`,
  /// in their order. Returns how many were answered; where none were, `to_test` means nothing and
  /// the candidates go to the narrow phase as they came.
  std::size_t split(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& to_test,
                    std::vector<Pair>& kept_colliding);
  /// The threads its comparisons and sorts may take (the same answers for any count).
  void set_threads(int threads) { threads_ = threads; }
  /// Keeps this frame's candidates and its colliding pairs (sorted) for the next frame's split.
  void record(std::span<const Pair> candidates, std::span<const Pair> colliding);
  /// A frame split but never recorded (its detection threw): its poses stand, its answers do not,
  /// so the next frame answers nothing from the cache.
  void forget() { candidates_.clear(); }

 private:
  UnmovedObjects unmoved_;
  std::vector<uint8_t> marks_;        ///< this frame's: 1 where the pose is last frame's
  std::vector<uint64_t> candidates_;  ///< last frame's, as sorted (i, j) keys
  std::vector<uint64_t> scratch_;     ///< the sort's room
  /// This frame's answer to each candidate: to test, or kept from last frame, apart or colliding.
  enum Answer : uint8_t { kTest, kApart, kColliding };
  std::vector<Answer> answers_;
  std::vector<Pair> colliding_;  ///< last frame's, sorted
  int threads_ = 1;
};

/// A replay's poses held for the device while this lives, where `wanted` (a pipeline that uploads
/// host poses with --upload-ahead, Pipeline::uploads_ahead): in the affine form, the poses
/// page-locked and registered with the device; in a rigid form (`form`, --pose-upload), every
/// frame converted once into that form in page-locked memory. A GPU phase then uploads each frame
/// as it is, without staging, and a replay's next frame while this one is detected (frame() says
/// where). Where the build has no CUDA, the registration or the allocation fails (the host locks
/// only so much memory), or a pose has no rigid form, nothing changes but the speed: the poses are
/// staged as any.
class PinnedPoses {
 public:
  PinnedPoses(std::span<const Pose> poses, bool wanted, PoseUpload form = PoseUpload::Affine);
  ~PinnedPoses();
  PinnedPoses(const PinnedPoses&) = delete;
  PinnedPoses& operator=(const PinnedPoses&) = delete;
  bool pinned() const { return pinned_ != nullptr || rigid_ != nullptr; }
  /// A frame of these poses and the next, with their rigid form where this holds one.
  FramePoses frame(std::span<const Pose> poses, std::span<const Pose> next) const;

 private:
  /// The rigid form of `frame` (within the held poses), or null.
  const void* rigid_of(std::span<const Pose> frame) const;

  std::span<const Pose> poses_;
  PoseUpload form_;
  void* pinned_ = nullptr;  ///< the registered poses
  void* rigid_ = nullptr;   ///< every pose in form_, page-locked
};

class Pipeline {
 public:
  /// Creates and prepares both strategies; throws UnsupportedError for unknown names.
  Pipeline(const SceneGeometry& geometry, const PipelineConfig& config);
  /// Detects one frame: the colliding pairs, sorted. Frames must come in order. `next`: the next
  /// frame's poses where the caller knows them (a replay), kept unchanged until that frame, which
  /// a GPU broad phase uploads while this frame is detected.
  std::vector<Pair> detect(std::span<const Pose> poses, FrameStats* stats = nullptr, std::span<const Pose> next = {});
  /// The same, for host poses as PinnedPoses::frame gives them (their rigid form too, where held).
  std::vector<Pair> detect(const FramePoses& frame, FrameStats* stats = nullptr);
  /// Whether a GPU phase uploads the host's poses each frame with --upload-ahead: a replay's poses
  /// are then worth registering with the device (PinnedPoses).
  bool uploads_ahead() const {
    return config_.options.uploads_ahead() &&
           (broad_info_->device == Device::Gpu || narrow_info_->device == Device::Gpu);
  }
  /// Whether detect_resident works: a broad phase that takes resident poses, chained to a narrow
  /// phase that takes queued candidates.
  bool takes_resident_poses() const;
  /// How this pipeline's broad phase hands its candidates to its narrow phase: on the device where
  /// both registry entries allow it, queued there where both allow it and the phases chain.
  Handoff handoff() const { return handoff_; }
  /// Throws UnsupportedError naming the phases where takes_resident_poses() is false.
  void require_resident_poses() const;
  /// As detect, from poses written on the device (a device motion's); require_resident_poses first.
  std::vector<Pair> detect_resident(const ResidentPoses& poses, FrameStats* stats = nullptr);
  /// Throws UnsupportedError naming the first pose this narrow phase cannot handle.
  void check_poses(std::span<const Pose> poses, std::size_t frame, const std::string& source) const;
  /// The last frame's stats, as detect's `stats` has them. A GPU phase's profile reads its timing
  /// events here: a frame timed without `stats` leaves those queries out of its time.
  FrameStats last_frame_stats() const;
  NarrowCounters counters() const { return narrow_->counters(); }
  const PipelineConfig& config() const { return config_; }

 private:
  /// One frame from host poses, or from resident ones where `resident` is set.
  std::vector<Pair> detect_frame(const FramePoses& poses, FrameStats* stats);

  PipelineConfig config_;
  const BroadStrategy* broad_info_;
  const NarrowStrategy* narrow_info_;
  Handoff handoff_ = Handoff::Host;
  std::unique_ptr<BroadPhase> broad_;
  std::unique_ptr<NarrowPhase> narrow_;
  FrameStats last_stats_;  ///< without the phases' profiles (last_frame_stats() adds them)
  StaticPairCache static_pairs_;
  std::vector<Pair> to_test_, kept_colliding_;  ///< the cache's split of a frame's candidates
  int threads_ = 1;                             ///< the CPU phases' (pair_threads), for the result's sort
  std::vector<Pair> sort_scratch_;
};

struct RunResult {
  std::vector<std::vector<Pair>> frames;  ///< colliding pairs per frame, sorted
  std::vector<FrameStats> stats;
  NarrowCounters counters;
};

/// Throws UnsupportedError naming the first pose of the replay that narrow phase `narrow` cannot
/// handle; builds nothing, so a run can be checked before its strategies are made.
void check_replay_poses(const Replay& replay, const std::string& narrow, const std::string& source);

/// How a run's pairs differ from the right ones, frame by frame (both sorted).
struct Disagreement {
  std::size_t missed = 0;  ///< pairs of `truth` absent from `got`
  std::size_t extra = 0;   ///< pairs of `got` absent from `truth`
};
Disagreement disagreement(const std::vector<std::vector<Pair>>& truth, const std::vector<std::vector<Pair>>& got);

/// Detects every frame of a recorded run. All poses are checked against the narrow phase first,
/// so that a run never stops half way. `source` names the poses in error messages.
RunResult run_replay(const Replay& replay, const PipelineConfig& config, const std::string& source = "poses",
                     const std::function<void(std::size_t)>& on_frame = {});

}  // namespace collide
