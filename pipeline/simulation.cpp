#include "simulation.hpp"

#include <algorithm>
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/stage.hpp"
#if COLLIDE_HAVE_CUDA
#include "device_motion.hpp"
#endif

namespace collide {

Pose pose_of(const ObjectState& state) { return make_similarity_pose(state.rotation, state.scale, state.position); }

void apply_elastic_response(std::vector<ObjectState>& objects, const std::vector<Vec3<double>>& centroids,
                            const std::vector<Pair>& pairs) {
  struct Impulse {
    uint32_t object, partner;
    Vec3<double> delta;
  };
  std::vector<Impulse> impulses;
  for (const Pair& p : pairs) {
    Vec3<double> delta;
    if (!elastic_exchange(objects[p.i], objects[p.j], centroids[p.i], centroids[p.j], delta)) continue;
    // i gains j's component along the line, and j gains i's (or the reflection off a fixed one).
    if (takes_impulses(objects[p.i])) impulses.push_back({p.i, p.j, delta});
    if (takes_impulses(objects[p.j])) impulses.push_back({p.j, p.i, -delta});
  }
  std::sort(impulses.begin(), impulses.end(), [](const Impulse& a, const Impulse& b) {
    return a.object != b.object ? a.object < b.object : a.partner < b.partner;
  });
  for (const Impulse& impulse : impulses)
    objects[impulse.object].velocity = objects[impulse.object].velocity + impulse.delta;
}

void advance(const SceneDescription& scene, std::vector<ObjectState>& objects, std::size_t frame) {
  const MotionStep step = scene.motion_step();
  const auto n = static_cast<std::int64_t>(objects.size());
  // Each object's step is a pure function of its state and (seed, object, frame): any split of
  // the objects over the cores gives the same states.
#pragma omp parallel for schedule(static) if (n >= 4096)
  for (std::int64_t i = 0; i < n; ++i) advance_object(step, objects[std::size_t(i)], uint64_t(i), frame);
}

void record_motion(const SceneDescription& scene,
                   const std::function<void(std::size_t frame, std::span<const Pose> poses)>& on_frame) {
  if (scene.response != ResponseModel::None)
    throw UnsupportedError("record_motion: a scene with a response needs detection every frame; use simulate");
  std::vector<ObjectState> objects = scene.objects;
  std::vector<Pose> poses(objects.size());
  const auto n = static_cast<std::int64_t>(objects.size());
  for (std::size_t f = 0; f < scene.frames; ++f) {
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (std::int64_t i = 0; i < n; ++i) poses[std::size_t(i)] = pose_of(objects[std::size_t(i)]);
    on_frame(f, poses);
    if (f + 1 < scene.frames) advance(scene, objects, f);
  }
}

Replay record_motion(const SceneDescription& scene) {
  Replay replay;
  replay.geometry = scene.geometry();
  replay.poses.reserve(scene.response == ResponseModel::None ? scene.frames * scene.objects.size() : 0);
  record_motion(scene, [&](std::size_t, std::span<const Pose> poses) {
    replay.poses.insert(replay.poses.end(), poses.begin(), poses.end());
  });
  return replay;
}

namespace {

SimulationResult simulate_on_device(const SceneDescription& scene, const PipelineConfig& config,
                                    const SimulationOptions& options,
                                    const std::function<void(std::size_t)>& on_frame) {
#if COLLIDE_HAVE_CUDA
  SimulationResult result;
  result.replay.geometry = options.geometry ? *options.geometry : scene.geometry();
  Pipeline pipeline(result.replay.geometry, config);
  pipeline.require_resident_poses();  // before the motion takes the device
  DeviceMotion motion(scene);
  std::vector<Pose> poses;
  if (options.record_poses) result.replay.poses.reserve(scene.frames * scene.objects.size());
  for (std::size_t f = 0; f < scene.frames; ++f) {
    set_stage("simulating frame %zu of %zu", f, scene.frames);
    FrameStats stats;
    std::vector<Pair> colliding = pipeline.detect_resident(motion.poses(), &stats);
    // The detection waited for the poses it read: the motion's events are complete.
    motion.time_frame(stats);
    if (options.record_poses || options.on_poses) motion.download_poses(poses);
    if (options.record_poses) result.replay.poses.insert(result.replay.poses.end(), poses.begin(), poses.end());
    if (options.on_poses) options.on_poses(f, poses);
    if (scene.response == ResponseModel::Elastic) motion.respond(colliding);
    result.run.frames.push_back(std::move(colliding));
    result.run.stats.push_back(stats);
    if (f + 1 < scene.frames) motion.advance(f);
    if (on_frame) on_frame(f);
  }
  result.run.counters = pipeline.counters();
  return result;
#else
  (void)scene, (void)config, (void)options, (void)on_frame;
  throw UnsupportedError("--motion device needs a build with CUDA");
#endif
}

}  // namespace

SimulationResult simulate(const SceneDescription& scene, const PipelineConfig& config,
                          const std::function<void(std::size_t)>& on_frame) {
  return simulate(scene, config, SimulationOptions{}, on_frame);
}

SimulationResult simulate(const SceneDescription& scene, const PipelineConfig& config, const SimulationOptions& options,
                          const std::function<void(std::size_t)>& on_frame) {
  if (options.motion == MotionDevice::Device) return simulate_on_device(scene, config, options, on_frame);
  SimulationResult result;
  result.replay.geometry = options.geometry ? *options.geometry : scene.geometry();
  const SceneGeometry& geometry = result.replay.geometry;
  Pipeline pipeline(geometry, config);
  std::vector<MeshSphere> spheres;
  for (const Mesh& mesh : geometry.meshes) spheres.push_back(bounding_sphere(mesh));

  std::vector<ObjectState> objects = scene.objects;
  std::vector<Pose> poses(objects.size());
  std::vector<Vec3<double>> centroids(objects.size());
  if (options.record_poses) result.replay.poses.reserve(scene.frames * objects.size());
  const auto n = static_cast<std::int64_t>(objects.size());
  for (std::size_t f = 0; f < scene.frames; ++f) {
    set_stage("simulating frame %zu of %zu", f, scene.frames);
#pragma omp parallel for schedule(static) if (n >= 4096)
    for (std::int64_t i = 0; i < n; ++i) poses[std::size_t(i)] = pose_of(objects[std::size_t(i)]);
    FrameStats stats;
    std::vector<Pair> colliding = pipeline.detect(poses, &stats);
    if (scene.response == ResponseModel::Elastic) {
#pragma omp parallel for schedule(static) if (n >= 4096)
      for (std::int64_t i = 0; i < n; ++i)
        centroids[std::size_t(i)] =
            poses[std::size_t(i)].affine.apply(spheres[geometry.object_mesh[std::size_t(i)]].center);
      apply_elastic_response(objects, centroids, colliding);
    }
    if (options.record_poses) result.replay.poses.insert(result.replay.poses.end(), poses.begin(), poses.end());
    if (options.on_poses) options.on_poses(f, poses);
    result.run.frames.push_back(std::move(colliding));
    result.run.stats.push_back(stats);
    if (f + 1 < scene.frames) advance(scene, objects, f);
    if (on_frame) on_frame(f);
  }
  result.run.counters = pipeline.counters();
  return result;
}

}  // namespace collide
