#pragma once
// Simulated runs: detection each frame, then an optional collision response that changes the
// following motion, then integration to the next frame. Frames are therefore sequential.
#include <functional>
#include <span>

#include "collide/scene_description.hpp"
#include "pipeline.hpp"

namespace collide {

/// The pose an object's state gives: rotation and scale about its origin, then the position.
Pose pose_of(const ObjectState& state);

/// Elastic response between equal masses: for each colliding pair whose centroids approach, the
/// velocity components along the line of centroids are exchanged. Impulses come from the
/// pre-response velocities and are summed per object in ascending partner order, so the result
/// does not depend on the order of `pairs`.
void apply_elastic_response(std::vector<ObjectState>& objects, const std::vector<Vec3<double>>& centroids,
                            const std::vector<Pair>& pairs);

/// Moves every object by one time step: linear motion, plus seeded Brownian steps when asked,
/// rotation by the angular velocity, and reflection off the walls.
void advance(const SceneDescription& scene, std::vector<ObjectState>& objects, std::size_t frame);

/// The poses of every frame when motion does not depend on detection (no response): the frames a
/// simulation would record, without detecting anything. Throws for a scene with a response.
Replay record_motion(const SceneDescription& scene);
/// The same frames handed to `on_frame` one at a time, none kept.
void record_motion(const SceneDescription& scene,
                   const std::function<void(std::size_t frame, std::span<const Pose> poses)>& on_frame);

struct SimulationResult {
  Replay replay;  ///< the poses of every frame, as a V-Collide run would record them (where asked)
  RunResult run;
};

enum class MotionDevice { Host, Device };

struct SimulationOptions {
  /// Where the motion and the response are computed. On the device (pipeline/device_motion.hpp)
  /// no pose crosses the bus; it needs GPU phases that chain. The device's log, cos and sin may
  /// round differently from the host's in the last bit: its Brownian and spinning trajectories
  /// are the host's to rounding, not bit for bit.
  MotionDevice motion = MotionDevice::Host;
  /// Keep every frame's poses in the result's replay (with the motion on the device: one copy back
  /// a frame).
  bool record_poses = true;
  /// Called with every frame's poses as they are detected, recorded or not (with the motion on the
  /// device: one copy back a frame).
  std::function<void(std::size_t frame, std::span<const Pose> poses)> on_poses;
  /// The geometry to detect on in place of scene.geometry(): the scene's own with its meshes'
  /// shapes modelled (--model, pipeline/model.hpp). The motion and the response stay the scene's.
  const SceneGeometry* geometry = nullptr;
};

SimulationResult simulate(const SceneDescription& scene, const PipelineConfig& config,
                          const std::function<void(std::size_t)>& on_frame = {});
SimulationResult simulate(const SceneDescription& scene, const PipelineConfig& config, const SimulationOptions& options,
                          const std::function<void(std::size_t)>& on_frame = {});

}  // namespace collide
