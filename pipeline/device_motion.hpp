#pragma once
// A simulated scene's motion integrated on the device (`collide simulate --motion device`): the
// objects' states live there, one kernel a frame moves them and writes the next frame's poses
// where a GPU broad phase reads them, so that no pose crosses the bus. The elastic response takes
// the frame's colliding pairs back up (8 bytes a pair) and applies the host's impulses in the
// host's order. The motion code is the host's (collide/motion.hpp).
#include <memory>
#include <span>
#include <vector>

#include "collide/scene_description.hpp"
#include "pipeline/pipeline.hpp"
#include "strategies/broad_phase.hpp"

namespace collide {

class DeviceMotion {
 public:
  /// Uploads the scene's initial states and writes frame 0's poses; throws UnsupportedError
  /// without a GPU.
  explicit DeviceMotion(const SceneDescription& scene);
  ~DeviceMotion();
  DeviceMotion(const DeviceMotion&) = delete;
  DeviceMotion& operator=(const DeviceMotion&) = delete;

  /// The current frame's poses on the device and the stream that wrote them (the frame's
  /// detection queues behind the step there).
  ResidentPoses poses() const;
  /// Applies the elastic response to the current frame's colliding pairs (canonical, each once):
  /// the same impulses as apply_elastic_response, summed per object in the same order.
  void respond(std::span<const Pair> colliding);
  /// Moves every object from `frame` to the next and writes that frame's poses. The current
  /// frame's detection must have finished (its wait returned).
  void advance(std::size_t frame);
  /// The current frame's poses, copied to the host (waits).
  void download_poses(std::vector<Pose>& out) const;
  /// The objects' states, copied to the host (waits).
  std::vector<ObjectState> download_states() const;
  /// Waits for the step queued last (advance), so that a frame timed after it starts with its
  /// poses already written.
  void wait() const;
  /// The frame's device times into `stats`: the step that wrote its poses (the last advance, and
  /// the respond before it; none for frame 0, whose poses the constructor wrote) and the span from
  /// that step's start (`step_in_span`; else from the broad phase's `started` event, the step
  /// left out) to the frame's last device work (the narrow phase's `finished` event). Only once
  /// the frame's detection has finished (its wait returned) and before the next respond.
  void time_frame(FrameStats& stats, bool step_in_span = true) const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace collide
