// Peer `bullet`: Bullet Physics 3.24 (Debian's libbullet-dev, its double-precision build) as a
// dynamic mesh-mesh pipeline, the way its GImpact documentation sets one up. Broad `bullet`:
// btDbvtBroadphase over every object's box (Bullet's own, from its shape), pairs read from its
// overlapping-pair cache. Narrow `bullet`: btGImpactMeshShape meshes (margin 0) and the
// collision algorithm btGImpactCollisionAlgorithm registers with the dispatcher; a pair
// collides where its manifold holds a point at distance 0 or less (Bullet also keeps points a
// little apart, within its contact-breaking threshold).
#include <BulletCollision/CollisionDispatch/btCollisionObjectWrapper.h>
#include <BulletCollision/Gimpact/btGImpactCollisionAlgorithm.h>
#include <BulletCollision/Gimpact/btGImpactShape.h>
#include <btBulletCollisionCommon.h>

#include <memory>

#include "peers.hpp"
#include "rigid_poses.hpp"

namespace collide {
namespace {

/// A mesh as a GImpact shape; Bullet keeps pointers into the vertex and index arrays.
struct GimpactMesh {
  std::vector<btScalar> vertices;
  std::vector<int> indices;
  std::unique_ptr<btTriangleIndexVertexArray> arrays;
  std::unique_ptr<btGImpactMeshShape> shape;
};

std::unique_ptr<GimpactMesh> build_shape(const Mesh& mesh, double scale) {
  auto m = std::make_unique<GimpactMesh>();
  for (const auto& t : mesh)
    for (const auto& v : t.v) {
      m->indices.push_back(int(m->vertices.size() / 3));
      m->vertices.insert(m->vertices.end(), {btScalar(scale * v.x), btScalar(scale * v.y), btScalar(scale * v.z)});
    }
  m->arrays = std::make_unique<btTriangleIndexVertexArray>(int(mesh.size()), m->indices.data(), 3 * int(sizeof(int)),
                                                           int(m->vertices.size() / 3), m->vertices.data(),
                                                           3 * int(sizeof(btScalar)));
  m->shape = std::make_unique<btGImpactMeshShape>(m->arrays.get());
  m->shape->setMargin(0);  // contact means touching, not within a margin
  m->shape->updateBound();
  return m;
}

/// Every object as a Bullet collision object, with the dispatcher GImpact registers with.
class BulletScene {
 public:
  BulletScene() : dispatcher_(&configuration_) { btGImpactCollisionAlgorithm::registerAlgorithm(&dispatcher_); }

  void prepare(const SceneGeometry& geometry) { objects_.prepare(geometry); }
  /// Poses every object; returns true on the first frame, when the objects were just made.
  bool pose(std::span<const Pose> poses) {
    return objects_.pose(
        poses, "Bullet", build_shape,
        [](std::size_t i, const std::unique_ptr<GimpactMesh>& mesh) {
          auto object = std::make_unique<btCollisionObject>();
          object->setCollisionShape(mesh->shape.get());
          object->setUserIndex(int(i));
          return object;
        },
        [](btCollisionObject& object, const peers::RigidPose& rigid) {
          const Mat3<double>& r = rigid.rotation;
          object.setWorldTransform(
              btTransform(btMatrix3x3(r.row[0].x, r.row[0].y, r.row[0].z, r.row[1].x, r.row[1].y, r.row[1].z,
                                      r.row[2].x, r.row[2].y, r.row[2].z),
                          btVector3(rigid.translation.x, rigid.translation.y, rigid.translation.z)));
        });
  }
  btCollisionObject& object(std::size_t i) { return objects_[i]; }
  std::size_t size() const { return objects_.size(); }
  btCollisionDispatcher& dispatcher() { return dispatcher_; }

 private:
  btDefaultCollisionConfiguration configuration_;
  btCollisionDispatcher dispatcher_;
  peers::PeerObjects<btCollisionObject, std::unique_ptr<GimpactMesh>> objects_;
};

class BulletBroad final : public HostBroadPhase {
 public:
  void prepare(const SceneGeometry& geometry) override {
    world_.reset();  // before the objects it holds
    scene_.prepare(geometry);
    broadphase_ = std::make_unique<btDbvtBroadphase>();
    world_ = std::make_unique<btCollisionWorld>(&scene_.dispatcher(), broadphase_.get(), &configuration_);
  }
  void find_host(std::span<const Pose> poses, std::vector<Pair>& out) override {
    if (scene_.pose(poses))
      for (std::size_t i = 0; i < scene_.size(); ++i) world_->addCollisionObject(&scene_.object(i));
    world_->updateAabbs();
    broadphase_->calculateOverlappingPairs(&scene_.dispatcher());
    out.clear();
    btBroadphasePairArray& pairs = broadphase_->getOverlappingPairCache()->getOverlappingPairArray();
    for (int k = 0; k < pairs.size(); ++k) {
      const auto* a = static_cast<const btCollisionObject*>(pairs[k].m_pProxy0->m_clientObject);
      const auto* b = static_cast<const btCollisionObject*>(pairs[k].m_pProxy1->m_clientObject);
      out.push_back(canonical_pair(uint32_t(a->getUserIndex()), uint32_t(b->getUserIndex())));
    }
  }
  ~BulletBroad() override { world_.reset(); }

 private:
  btDefaultCollisionConfiguration configuration_;
  BulletScene scene_;
  std::unique_ptr<btDbvtBroadphase> broadphase_;
  std::unique_ptr<btCollisionWorld> world_;
};

class BulletNarrow final : public HostNarrowPhase {
 public:
  void prepare(const SceneGeometry& geometry) override {
    scene_.prepare(geometry);
    counters_ = {};
  }
  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    scene_.pose(poses);
    out.clear();
    btDispatcherInfo info;
    btCollisionDispatcher& dispatcher = scene_.dispatcher();
    for (const Pair& p : candidates) {
      btCollisionObject& a = scene_.object(p.i);
      btCollisionObject& b = scene_.object(p.j);
      const btCollisionObjectWrapper wa(nullptr, a.getCollisionShape(), &a, a.getWorldTransform(), -1, -1);
      const btCollisionObjectWrapper wb(nullptr, b.getCollisionShape(), &b, b.getWorldTransform(), -1, -1);
      btCollisionAlgorithm* algorithm = dispatcher.findAlgorithm(&wa, &wb, nullptr, BT_CONTACT_POINT_ALGORITHMS);
      btManifoldResult result(&wa, &wb);
      algorithm->processCollision(&wa, &wb, info, &result);
      btManifoldArray manifolds;
      algorithm->getAllContactManifolds(manifolds);
      bool touching = false;
      for (int m = 0; m < manifolds.size() && !touching; ++m)
        for (int c = 0; c < manifolds[m]->getNumContacts() && !touching; ++c)
          touching = manifolds[m]->getContactPoint(c).getDistance() <= 0;
      algorithm->~btCollisionAlgorithm();
      dispatcher.freeCollisionAlgorithm(algorithm);
      counters_.add_pair(0, 0);  // Bullet does not count its tests
      if (touching) out.push_back(p);
    }
  }
  NarrowCounters counters() const override { return counters_; }

 private:
  BulletScene scene_;
  NarrowCounters counters_;
};

}  // namespace

std::unique_ptr<BroadPhase> make_bullet_broad(const StrategyOptions&, const OptionValues&) {
  return std::make_unique<BulletBroad>();
}

std::unique_ptr<NarrowPhase> make_bullet_narrow(const StrategyOptions& options, const OptionValues&) {
  if (options.precision != Precision::Double)
    throw UnsupportedError("peer 'bullet' computes in double only, not " + std::string(to_string(options.precision)));
  return std::make_unique<BulletNarrow>();
}

}  // namespace collide
