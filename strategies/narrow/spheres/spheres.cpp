// narrow `spheres`: a pair of two analytic spheres (SceneGeometry::shapes) collides iff their
// surfaces meet, |r1 - r2| <= |c1 - c2| <= r1 + r2, with world centres and scaled radii computed in
// double from similarity poses. Double compares squared distances in double; filtered and exact
// compare them in exact rationals (exact_spheres_meet), the true answer for those doubles. A pair of
// a capsule and a capsule or a sphere follows capsule_rule.hpp (in filtered and exact,
// exact_capsules_meet). Float decides them as double does, conservative as exact does (so it
// neither misses nor adds a pair). Every other pair (a mesh, a box or a
// polytope on either side) goes to `obb-tree` in the same precision, so the strategy runs on any
// scene. Both spread their pairs over threads (--threads).
//
// narrow `shapes`: the same, and in double also the pairs of an analytic box with a box or a sphere
// (box_contact.hpp), and of an analytic capsule with a capsule, a sphere, a box or a triangle mesh
// (capsule_contact.hpp; the mesh's own triangles, each a segment-triangle distance, those of the
// leaves of its OBB tree that the capsule can reach: capsule_tree.hpp, on obb-tree's trees), and
// of an analytic convex polytope with a polytope, a box, a sphere or a capsule
// (convex_contact.hpp); a polytope and a mesh go to `obb-tree`, the polytope's mesh being the
// polytope. A sphere is a capsule of zero length: against a mesh it is decided as one, not on its
// tessellation. In filtered, exact and conservative the box and polytope pairs go to `obb-tree`: a
// box's or a polytope's mesh is the shape exactly, so the exact answer on its triangles is the
// shape's; a capsule's pairs, and a sphere's with a box or a polytope, are decided in exact
// rationals (exact_capsules_meet, exact_capsule_meets_triangle), every such mode alike, down the
// same trees.
#include <string>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/exact.hpp"
#include "strategies/cpu_strategies.hpp"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "strategies/narrow/spheres/box_contact.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"
#include "strategies/narrow/spheres/capsule_tree.hpp"
#include "strategies/narrow/spheres/convex_contact.hpp"
#include "strategies/narrow/spheres/sphere_contact.hpp"
#include "strategies/parallel.hpp"

namespace collide {
namespace {

class ShapesNarrow final : public HostNarrowPhase {
 public:
  // `double_trees`: in float, where the fallback's trees are float, an obb-tree in double whose trees
  // the capsules' and spheres' walks take (null: the fallback's own).
  ShapesNarrow(std::string name, Precision mode, bool shapes, std::unique_ptr<NarrowPhase> fallback,
               std::unique_ptr<NarrowPhase> double_trees, int threads)
      : name_(std::move(name)), in_double_(mode == Precision::Double || mode == Precision::Float),
        shapes_strategy_(shapes), boxes_(shapes && in_double_), fallback_(std::move(fallback)),
        double_trees_(std::move(double_trees)), threads_(threads) {}

  // Copies what it reads of the scene: the geometry a caller prepares with need not outlive it.
  void prepare(const SceneGeometry& geometry) override {
    object_mesh_ = geometry.object_mesh;
    shapes_.resize(geometry.meshes.size());
    bool round = false, polytopes = false;
    for (std::size_t m = 0; m < shapes_.size(); ++m) {
      shapes_[m] = geometry.shape_of_mesh(m);
      round = round || shapes_[m].kind == AnalyticShape::Kind::Capsule ||
              shapes_[m].kind == AnalyticShape::Kind::Sphere;
      polytopes = polytopes || shapes_[m].kind == AnalyticShape::Kind::Convex;
    }
    // A box meets a polytope as the polytope its mesh is (its triangles tile it).
    box_polytopes_.assign(geometry.meshes.size(), {});
    if (polytopes && boxes_)
      for (std::size_t m = 0; m < shapes_.size(); ++m)
        if (shapes_[m].kind == AnalyticShape::Kind::Box) {
          std::string why;
          std::optional<ConvexPolytope> p = convex_polytope_of_mesh(geometry.meshes[m], why);
          if (!p) throw InputError("mesh " + std::to_string(m) + ": a box whose mesh is no convex polytope: " + why);
          box_polytopes_[m] = std::move(*p);
        }
    fallback_->prepare(geometry);
    // A capsule or a sphere meets a mesh's own triangles (in filtered and exact a box's and a
    // polytope's too) down the mesh's tree: the fallback's, which has one for every mesh.
    mesh_radius_.clear();
    if (round && shapes_strategy_) {
      if (double_trees_) double_trees_->prepare(geometry);
      forest_ = view_of(obb_tree_forest(double_trees_ ? *double_trees_ : *fallback_));
      mesh_radius_ = mesh_radii(geometry.meshes);
    }
    threads_state_.assign(std::size_t(threads_), {});
  }

  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    meshes_.clear();
    for (const Pair& pair : candidates)
      if (!analytic_pair(pair)) meshes_.push_back(pair);
    parallel::decide_pairs(candidates, threads_state_, hits_, out, [&](ThreadState& state, const Pair& pair) {
      if (!analytic_pair(pair)) return false;  // the fallback's, below
      ++state.shape_pairs;
      return decide(poses, pair, state);
    });
    if (meshes_.empty()) return;
    fallback_->collide(poses, meshes_, fallback_hits_);
    out.insert(out.end(), fallback_hits_.begin(), fallback_hits_.end());
  }

  NarrowCounters counters() const override {
    NarrowCounters c = fallback_->counters();
    for (const ThreadState& state : threads_state_) {
      c.pairs_tested += state.shape_pairs;  // a pair of two shapes takes no box or triangle test
      c.box_tests += state.walk.box_tests;
      c.triangle_tests += state.walk.triangle_tests;
      c.escalated_tests += state.exact_tests;
    }
    return c;
  }

 private:
  struct alignas(64) ThreadState {
    uint64_t shape_pairs = 0;
    CapsuleWalk walk;          ///< a capsule down a mesh's tree: its node and triangle tests
    uint64_t exact_tests = 0;  ///< filtered, exact: capsule tests in exact rationals
    PlacedPolytope placed;     ///< room for the second polytope of a pair, in the first's frame
  };

  bool analytic_pair(const Pair& pair) const {
    using Kind = AnalyticShape::Kind;
    const Kind a = shapes_[object_mesh_[pair.i]].kind, b = shapes_[object_mesh_[pair.j]].kind;
    const bool round_a = a == Kind::Sphere || a == Kind::Capsule, round_b = b == Kind::Sphere || b == Kind::Capsule;
    if (round_a && round_b) return true;  // spheres and capsules, in both strategies
    if (!shapes_strategy_) return false;
    if (round_a || round_b) return true;  // every mode: a sphere with anything else as a capsule
    // A polytope and a mesh: obb-tree on the polytope's own triangles, which are the polytope.
    return boxes_ && a != Kind::Mesh && b != Kind::Mesh;
  }

  bool decide(std::span<const Pose> poses, const Pair& pair, ThreadState& state) const {
    using Kind = AnalyticShape::Kind;
    const AnalyticShape& a = shapes_[object_mesh_[pair.i]];
    const AnalyticShape& b = shapes_[object_mesh_[pair.j]];
    const Pose& pa = poses[pair.i];
    const Pose& pb = poses[pair.j];
    if (!pa.similarity || !pb.similarity)
      throw UnsupportedError("narrow phase '" + name_ + "' needs rigid poses with uniform scale");
    // A sphere as a capsule of zero length: against a mesh in every mode, against a box or a
    // polytope in filtered and exact (double has their own tests, below).
    const bool sphere_a = a.kind == Kind::Sphere, sphere_b = b.kind == Kind::Sphere;
    const Kind beside_sphere = sphere_a ? b.kind : a.kind;
    const bool sphere_as_capsule = shapes_strategy_ && sphere_a != sphere_b && beside_sphere != Kind::Capsule &&
                                   (beside_sphere == Kind::Mesh || !in_double_);
    if (a.kind == Kind::Capsule || b.kind == Kind::Capsule || sphere_as_capsule) {
      const bool a_capsule = a.kind == Kind::Capsule || (sphere_as_capsule && sphere_a);
      const AnalyticShape& other = a_capsule ? b : a;
      const Pose& other_pose = a_capsule ? pb : pa;
      const WorldCapsule capsule = a_capsule ? world_capsule(a, pa) : world_capsule(b, pb);
      if (!in_double_)
        return capsule_meets_exactly(capsule, other, other_pose, object_mesh_[a_capsule ? pair.j : pair.i], state);
      if (other.kind == Kind::Mesh) {
        const uint32_t mesh = object_mesh_[a_capsule ? pair.j : pair.i];
        return capsule_meets_tree_double(capsule_in_model_frame(capsule, other_pose), forest_, forest_.mesh_root[mesh],
                                         mesh_radius_[mesh], state.walk);
      }
      if (other.kind == Kind::Box) return capsule_meets_box_double(capsule, world_box(other, other_pose));
      if (other.kind == Kind::Convex)
        return polytope_meets_capsule_double(*other.polytope, capsule_in_model_frame(capsule, other_pose));
      return capsules_meet_double(capsule, world_capsule(other, other_pose));
    }
    if (a.kind == Kind::Convex || b.kind == Kind::Convex) {
      // In the frame of a polytope: the other polytope (or box) placed there, or the sphere moved there.
      const bool a_convex = a.kind == Kind::Convex;
      const ConvexPolytope& polytope = *(a_convex ? a : b).polytope;
      const Pose& pose = a_convex ? pa : pb;
      const AnalyticShape& other = a_convex ? b : a;
      const Pose& other_pose = a_convex ? pb : pa;
      if (other.kind == Kind::Sphere)
        return polytope_meets_capsule_double(polytope, capsule_in_model_frame(world_capsule(other, other_pose), pose));
      const ConvexPolytope& second =
          other.kind == Kind::Convex ? *other.polytope : box_polytopes_[object_mesh_[a_convex ? pair.j : pair.i]];
      place(second, relative_map(pose, other_pose), state.placed);
      return polytopes_meet_double(polytope, state.placed);
    }
    if (a.kind == Kind::Box && b.kind == Kind::Box) return boxes_meet_double(world_box(a, pa), world_box(b, pb));
    if (a.kind == Kind::Box)
      return sphere_meets_box_double(pb.affine.apply(b.center), pb.scale * b.radius, world_box(a, pa));
    if (b.kind == Kind::Box)
      return sphere_meets_box_double(pa.affine.apply(a.center), pa.scale * a.radius, world_box(b, pb));
    const Vec3<double> ca = pa.affine.apply(a.center), cb = pb.affine.apply(b.center);
    const double ra = pa.scale * a.radius, rb = pb.scale * b.radius;
    return in_double_ ? spheres_meet_double(ca, ra, cb, rb) : exact_spheres_meet(ca, ra, cb, rb);
  }

  // Filtered and exact: a capsule against a capsule or a sphere, or against the other's triangles
  // moved into world coordinates in double, as the oracle moves them, in exact rationals (no
  // cheaper stage: filtered is exact), down the other's tree.
  bool capsule_meets_exactly(const WorldCapsule& c, const AnalyticShape& other, const Pose& pose, uint32_t mesh,
                             ThreadState& state) const {
    using Kind = AnalyticShape::Kind;
    ++state.exact_tests;
    if (other.kind == Kind::Sphere || other.kind == Kind::Capsule) {
      const WorldCapsule o = world_capsule(other, pose);
      return exact_capsules_meet(c.a, c.b, c.radius, o.a, o.b, o.radius);
    }
    return capsule_meets_tree_exactly(c, forest_, forest_.mesh_root[mesh], pose.affine, mesh_radius_[mesh], state.walk);
  }

  std::string name_;
  // The shapes' own tests: in double (double, and float, whose answers they give: these tests cost
  // no more in double on a CPU), or in exact rationals (filtered, exact, and conservative, which
  // may then neither miss nor add a pair). Mesh pairs take the fallback's own precision.
  bool in_double_;
  bool shapes_strategy_;  // `shapes` (capsules, boxes, polytopes), not `spheres`
  bool boxes_;            // box and polytope pairs decided here (in double and float only)
  std::unique_ptr<NarrowPhase> fallback_, double_trees_;
  int threads_;
  std::vector<uint32_t> object_mesh_;
  std::vector<AnalyticShape> shapes_;          ///< a mesh's
  ObbForestView<double> forest_{};             ///< the fallback's trees, where capsules exist
  std::vector<double> mesh_radius_;            ///< a mesh's largest absolute coordinate, where capsules exist
  std::vector<ConvexPolytope> box_polytopes_;  ///< a box's, where polytopes may meet it
  std::vector<ThreadState> threads_state_;
  std::vector<uint8_t> hits_;
  std::vector<Pair> meshes_, fallback_hits_;
};

}  // namespace

namespace {

std::unique_ptr<NarrowPhase> make_shapes_named(const std::string& name, bool boxes, const StrategyOptions& options,
                                               const OptionValues& values) {
  std::unique_ptr<NarrowPhase> double_trees;
  if (boxes && options.precision == Precision::Float) {
    StrategyOptions in_double = options;
    in_double.precision = Precision::Double;
    double_trees = make_obb_tree(in_double, values);
  }
  return std::make_unique<ShapesNarrow>(name, options.precision, boxes, make_obb_tree(options, values),
                                        std::move(double_trees), threads_of(values));
}

}  // namespace

std::unique_ptr<NarrowPhase> make_spheres(const StrategyOptions& options, const OptionValues& values) {
  return make_shapes_named("spheres", false, options, values);
}

std::unique_ptr<NarrowPhase> make_shapes(const StrategyOptions& options, const OptionValues& values) {
  return make_shapes_named("shapes", true, options, values);
}

}  // namespace collide
