#pragma once
// What the peer libraries (FCL, Bullet) need of a pose: they move objects rigidly, so an object's
// uniform scale is baked into a scaled copy of its mesh, one per (mesh, scale), and must stay the
// same from frame to frame.
#include <cmath>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "collide/error.hpp"
#include "collide/scene.hpp"

namespace collide::peers {

struct RigidPose {
  Mat3<double> rotation;  ///< row-major
  Vec3<double> translation;
};

/// Each object's scale, fixed at its first pose; later poses must keep it (within the relative
/// 1e-6 that makes a pose a similarity: a recorded scale of 1 wobbles in its last digits).
class ObjectScales {
 public:
  void reset(std::size_t objects) { scale_.assign(objects, 0.0); }
  /// The rigid part of object `i`'s pose; throws UnsupportedError where its scale changed or the
  /// pose is no similarity.
  RigidPose rigid(std::size_t i, const Pose& pose, const char* library) {
    if (!pose.similarity)
      throw UnsupportedError(std::string(library) + " moves objects rigidly: object " + std::to_string(i) +
                             " has a pose with non-uniform scale or shear");
    if (scale_[i] == 0) scale_[i] = pose.scale;
    if (std::fabs(pose.scale - scale_[i]) > 1e-6 * scale_[i])
      throw UnsupportedError(std::string(library) + " moves objects rigidly: object " + std::to_string(i) +
                             " changes its scale from " + std::to_string(scale_[i]) + " to " +
                             std::to_string(pose.scale));
    return {(1.0 / pose.scale) * pose.affine.linear, pose.affine.translation};
  }
  double operator[](std::size_t i) const { return scale_[i]; }

 private:
  std::vector<double> scale_;
};

/// One model a (mesh, scale), built on first use by `build(mesh, scale)`.
template <class Model>
class ScaledModels {
 public:
  template <class Build>
  Model& get(uint32_t mesh, double scale, Build&& build) {
    auto [it, fresh] = models_.try_emplace({mesh, scale});
    if (fresh) it->second = build(mesh, scale);
    return it->second;
  }
  void clear() { models_.clear(); }

 private:
  std::map<std::pair<uint32_t, double>, Model> models_;
};

/// Every object of a scene as a peer library's object: made on its first pose from the model of
/// its (mesh, scale), moved on each later one.
template <class Object, class Model>
class PeerObjects {
 public:
  void prepare(const SceneGeometry& geometry) {
    geometry_ = &geometry;
    models_.clear();
    objects_.clear();
    scales_.reset(geometry.object_count());
  }
  /// `build(mesh, scale)` makes a model, `make(object index, model)` an object, `move(object,
  /// rigid pose)` places one. Returns true on the first frame, when the objects were just made.
  template <class Build, class Make, class Move>
  bool pose(std::span<const Pose> poses, const char* library, Build&& build, Make&& make, Move&& move) {
    const bool fresh = objects_.empty();
    if (fresh) objects_.resize(poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const RigidPose rigid = scales_.rigid(i, poses[i], library);
      if (!objects_[i]) {
        Model& model = models_.get(geometry_->object_mesh[i], scales_[i],
                                   [&](uint32_t mesh, double scale) { return build(geometry_->meshes[mesh], scale); });
        objects_[i] = make(i, model);
      }
      move(*objects_[i], rigid);
    }
    return fresh;
  }
  Object& operator[](std::size_t i) { return *objects_[i]; }
  std::size_t size() const { return objects_.size(); }

 private:
  const SceneGeometry* geometry_ = nullptr;
  ScaledModels<Model> models_;
  std::vector<std::unique_ptr<Object>> objects_;
  ObjectScales scales_;
};

}  // namespace collide::peers
