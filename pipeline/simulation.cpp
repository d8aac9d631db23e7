#include "simulation.hpp"

#include <Eigen/Geometry>
#include <algorithm>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"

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
    const Vec3<double> axis = centroids[p.j] - centroids[p.i];
    const double length2 = dot(axis, axis);
    if (length2 == 0) continue;  // coincident centroids: no line to exchange along
    const Vec3<double> n = (1.0 / std::sqrt(length2)) * axis;
    const double closing = dot(objects[p.j].velocity - objects[p.i].velocity, n);
    if (closing >= 0) continue;  // already separating
    const Vec3<double> delta = closing * n;  // i gains j's component along n, and j gains i's
    impulses.push_back({p.i, p.j, delta});
    impulses.push_back({p.j, p.i, -delta});
  }
  std::sort(impulses.begin(), impulses.end(),
            [](const Impulse& a, const Impulse& b) { return a.object != b.object ? a.object < b.object : a.partner < b.partner; });
  for (const Impulse& impulse : impulses) objects[impulse.object].velocity = objects[impulse.object].velocity + impulse.delta;
}

void advance(const SceneDescription& scene, std::vector<ObjectState>& objects, std::size_t frame) {
  const double dt = scene.dt;
  const double step_sigma = scene.brownian_sigma * std::sqrt(dt);
  for (std::size_t i = 0; i < objects.size(); ++i) {
    ObjectState& o = objects[i];
    o.position = o.position + dt * o.velocity;
    if (scene.motion == MotionModel::Brownian) {
      // Six numbers per object per frame: three normals, two uniforms each.
      const uint64_t counter = 6 * uint64_t(frame);
      for (int k = 0; k < 3; ++k) o.position[k] += step_sigma * normal(scene.seed, i, counter + 2 * k);
    }
    const Eigen::Vector3d w(o.angular_velocity.x, o.angular_velocity.y, o.angular_velocity.z);
    if (w.norm() > 0) {
      Eigen::Matrix3d r;
      for (int k = 0; k < 3; ++k) r.row(k) << o.rotation.row[k].x, o.rotation.row[k].y, o.rotation.row[k].z;
      r = Eigen::AngleAxisd(w.norm() * dt, w.normalized()).toRotationMatrix() * r;
      for (int k = 0; k < 3; ++k) o.rotation.row[k] = {r(k, 0), r(k, 1), r(k, 2)};
    }
    if (scene.walls) {
      for (int k = 0; k < 3; ++k) {
        const double lo = scene.walls->lo[k], hi = scene.walls->hi[k];
        if (o.position[k] < lo) {
          o.position[k] = std::min(2 * lo - o.position[k], hi);
          o.velocity[k] = std::fabs(o.velocity[k]);
        } else if (o.position[k] > hi) {
          o.position[k] = std::max(2 * hi - o.position[k], lo);
          o.velocity[k] = -std::fabs(o.velocity[k]);
        }
      }
    }
  }
}

Replay record_motion(const SceneDescription& scene) {
  if (scene.response != ResponseModel::None)
    throw UnsupportedError("record_motion: a scene with a response needs detection every frame; use simulate");
  Replay replay;
  replay.geometry = scene.geometry();
  std::vector<ObjectState> objects = scene.objects;
  replay.poses.reserve(scene.frames * objects.size());
  for (std::size_t f = 0; f < scene.frames; ++f) {
    for (const ObjectState& o : objects) replay.poses.push_back(pose_of(o));
    if (f + 1 < scene.frames) advance(scene, objects, f);
  }
  return replay;
}

SimulationResult simulate(const SceneDescription& scene, const PipelineConfig& config,
                          const std::function<void(std::size_t)>& on_frame) {
  SimulationResult result;
  result.replay.geometry = scene.geometry();
  const SceneGeometry& geometry = result.replay.geometry;
  Pipeline pipeline(geometry, config);
  std::vector<MeshSphere> spheres;
  for (const Mesh& mesh : geometry.meshes) spheres.push_back(bounding_sphere(mesh));

  std::vector<ObjectState> objects = scene.objects;
  std::vector<Pose> poses(objects.size());
  std::vector<Vec3<double>> centroids(objects.size());
  result.replay.poses.reserve(scene.frames * objects.size());
  for (std::size_t f = 0; f < scene.frames; ++f) {
    for (std::size_t i = 0; i < objects.size(); ++i) poses[i] = pose_of(objects[i]);
    FrameStats stats;
    std::vector<Pair> colliding = pipeline.detect(poses, &stats);
    if (scene.response == ResponseModel::Elastic) {
      for (std::size_t i = 0; i < objects.size(); ++i)
        centroids[i] = poses[i].affine.apply(spheres[geometry.object_mesh[i]].center);
      apply_elastic_response(objects, centroids, colliding);
    }
    result.replay.poses.insert(result.replay.poses.end(), poses.begin(), poses.end());
    result.run.frames.push_back(std::move(colliding));
    result.run.stats.push_back(stats);
    if (f + 1 < scene.frames) advance(scene, objects, f);
    if (on_frame) on_frame(f);
  }
  result.run.counters = pipeline.counters();
  return result;
}

}  // namespace collide
