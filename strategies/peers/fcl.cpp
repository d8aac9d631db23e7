// Peer `fcl`: the Flexible Collision Library (FCL 0.7, Debian's libfcl-dev), in double, as its
// documentation sets it up for many moving meshes. Broad `fcl`: DynamicAABBTreeCollisionManager
// over each object's axis-aligned box (FCL's own, from its mesh's local box). Narrow `fcl`:
// BVHModel meshes of OBBRSS volumes (its default for mesh collision), `fcl-obb` of OBBs, decided
// by fcl::collide asking for one contact and no contact data: the yes/no answer.
#include <fcl/fcl.h>

#include <memory>

#include "peers.hpp"
#include "rigid_poses.hpp"

namespace collide {
namespace {

template <class Volume>
std::shared_ptr<fcl::BVHModel<Volume>> build_model(const Mesh& mesh, double scale) {
  std::vector<fcl::Vector3d> vertices;
  std::vector<fcl::Triangle> triangles;
  vertices.reserve(3 * mesh.size());
  for (const auto& t : mesh) {
    const std::size_t first = vertices.size();
    for (const auto& v : t.v) vertices.emplace_back(scale * v.x, scale * v.y, scale * v.z);
    triangles.emplace_back(first, first + 1, first + 2);
  }
  auto model = std::make_shared<fcl::BVHModel<Volume>>();
  model->beginModel(int(triangles.size()), int(vertices.size()));
  model->addSubModel(vertices, triangles);
  model->endModel();
  return model;
}

/// Every object as an FCL collision object, posed for the current frame.
template <class Volume>
class FclScene {
 public:
  void prepare(const SceneGeometry& geometry) { objects_.prepare(geometry); }
  /// Poses every object; returns true on the first frame, when the objects were just made.
  bool pose(std::span<const Pose> poses) {
    return objects_.pose(
        poses, "FCL", build_model<Volume>,
        [](std::size_t i, const Model& model) {
          auto object = std::make_unique<fcl::CollisionObjectd>(model);
          object->setUserData(reinterpret_cast<void*>(static_cast<uintptr_t>(i)));
          return object;
        },
        [](fcl::CollisionObjectd& object, const peers::RigidPose& rigid) {
          fcl::Matrix3d rotation;
          for (int r = 0; r < 3; ++r)
            rotation.row(r) << rigid.rotation.row[r].x, rigid.rotation.row[r].y, rigid.rotation.row[r].z;
          object.setTransform(rotation, fcl::Vector3d(rigid.translation.x, rigid.translation.y, rigid.translation.z));
          object.computeAABB();
        });
  }
  fcl::CollisionObjectd& object(std::size_t i) { return objects_[i]; }
  std::vector<fcl::CollisionObjectd*> all() {
    std::vector<fcl::CollisionObjectd*> v;
    for (std::size_t i = 0; i < objects_.size(); ++i) v.push_back(&objects_[i]);
    return v;
  }

 private:
  using Model = std::shared_ptr<fcl::BVHModel<Volume>>;
  peers::PeerObjects<fcl::CollisionObjectd, Model> objects_;
};

uint32_t index_of(const fcl::CollisionObjectd* o) { return uint32_t(reinterpret_cast<uintptr_t>(o->getUserData())); }

class FclBroad final : public HostBroadPhase {
 public:
  void prepare(const SceneGeometry& geometry) override {
    scene_.prepare(geometry);
    manager_ = std::make_unique<fcl::DynamicAABBTreeCollisionManagerd>();
  }
  void find_host(std::span<const Pose> poses, std::vector<Pair>& out) override {
    if (scene_.pose(poses)) {
      manager_->registerObjects(scene_.all());
      manager_->setup();
    } else {
      manager_->update();  // refits the tree to the moved boxes
    }
    out.clear();
    manager_->collide(&out, [](fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* pairs) {
      static_cast<std::vector<Pair>*>(pairs)->push_back(canonical_pair(index_of(a), index_of(b)));
      return false;  // go on: every overlapping pair
    });
  }

 private:
  FclScene<fcl::OBBRSSd> scene_;
  std::unique_ptr<fcl::DynamicAABBTreeCollisionManagerd> manager_;
};

template <class Volume>
class FclNarrow final : public HostNarrowPhase {
 public:
  void prepare(const SceneGeometry& geometry) override {
    scene_.prepare(geometry);
    counters_ = {};
  }
  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    scene_.pose(poses);
    out.clear();
    const fcl::CollisionRequestd request(1, false);  // one contact, no contact data
    for (const Pair& p : candidates) {
      fcl::CollisionResultd result;
      fcl::collide(&scene_.object(p.i), &scene_.object(p.j), request, result);
      counters_.add_pair(0, 0);  // FCL does not count its tests
      if (result.isCollision()) out.push_back(p);
    }
  }
  NarrowCounters counters() const override { return counters_; }

 private:
  FclScene<Volume> scene_;
  NarrowCounters counters_;
};

void require_double(const StrategyOptions& options, const char* name) {
  if (options.precision != Precision::Double)
    throw UnsupportedError(std::string("peer '") + name + "' computes in double only, not " +
                           std::string(to_string(options.precision)));
}

}  // namespace

std::unique_ptr<BroadPhase> make_fcl_broad(const StrategyOptions&, const OptionValues&) {
  return std::make_unique<FclBroad>();
}

std::unique_ptr<NarrowPhase> make_fcl_narrow(const StrategyOptions& options, const OptionValues&) {
  require_double(options, "fcl");
  return std::make_unique<FclNarrow<fcl::OBBRSSd>>();
}

std::unique_ptr<NarrowPhase> make_fcl_obb_narrow(const StrategyOptions& options, const OptionValues&) {
  require_double(options, "fcl-obb");
  return std::make_unique<FclNarrow<fcl::OBBd>>();
}

}  // namespace collide
