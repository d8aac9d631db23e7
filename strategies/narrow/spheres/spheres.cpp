// narrow `spheres`: a pair of two analytic spheres (SceneGeometry::shapes) collides iff their
// surfaces meet, |r1 - r2| <= |c1 - c2| <= r1 + r2, with world centres and scaled radii computed in
// double from similarity poses. Double compares squared distances in double; filtered and exact
// compare them in exact rationals (exact_spheres_meet), the true answer for those doubles. Float
// and conservative are refused. Every other pair (a mesh on either side) goes to `obb-tree` in the
// same precision, so the strategy runs on any scene.
#include "collide/error.hpp"
#include "collide/exact.hpp"
#include "strategies/cpu_strategies.hpp"
#include "strategies/narrow/spheres/sphere_contact.hpp"

namespace collide {
namespace {

class SpheresNarrow final : public HostNarrowPhase {
 public:
  SpheresNarrow(Precision mode, std::unique_ptr<NarrowPhase> fallback) : mode_(mode), fallback_(std::move(fallback)) {}

  // Copies what it reads of the scene: the geometry a caller prepares with need not outlive it.
  void prepare(const SceneGeometry& geometry) override {
    object_mesh_ = geometry.object_mesh;
    shapes_.resize(geometry.meshes.size());
    for (std::size_t m = 0; m < shapes_.size(); ++m) shapes_[m] = geometry.shape_of_mesh(m);
    fallback_->prepare(geometry);
    sphere_pairs_ = 0;
  }

  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    out.clear();
    meshes_.clear();
    for (const Pair& pair : candidates) {
      const AnalyticShape& a = shapes_[object_mesh_[pair.i]];
      const AnalyticShape& b = shapes_[object_mesh_[pair.j]];
      if (a.kind != AnalyticShape::Kind::Sphere || b.kind != AnalyticShape::Kind::Sphere) {
        meshes_.push_back(pair);
        continue;
      }
      const Pose& pa = poses[pair.i];
      const Pose& pb = poses[pair.j];
      if (!pa.similarity || !pb.similarity)
        throw UnsupportedError("narrow phase 'spheres' needs rigid poses with uniform scale");
      const Vec3<double> ca = pa.affine.apply(a.center), cb = pb.affine.apply(b.center);
      const double ra = pa.scale * a.radius, rb = pb.scale * b.radius;
      const bool meet = mode_ == Precision::Double ? spheres_meet_double(ca, ra, cb, rb)
                                                   : exact_spheres_meet(ca, ra, cb, rb);
      ++sphere_pairs_;
      if (meet) out.push_back(pair);
    }
    if (meshes_.empty()) return;
    fallback_->collide(poses, meshes_, hits_);
    out.insert(out.end(), hits_.begin(), hits_.end());
  }

  NarrowCounters counters() const override {
    NarrowCounters c = fallback_->counters();
    c.pairs_tested += sphere_pairs_;  // a sphere pair takes no box or triangle test
    return c;
  }

 private:
  Precision mode_;  // Double, Filtered or Exact
  std::unique_ptr<NarrowPhase> fallback_;
  std::vector<uint32_t> object_mesh_;
  std::vector<AnalyticShape> shapes_;  ///< a mesh's
  uint64_t sphere_pairs_ = 0;
  std::vector<Pair> meshes_, hits_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_spheres(const StrategyOptions& options, const OptionValues& values) {
  if (options.precision != Precision::Double && options.precision != Precision::Filtered &&
      options.precision != Precision::Exact)
    throw UnsupportedError("narrow phase 'spheres' computes in double, filtered and exact, not " +
                           std::string(to_string(options.precision)));
  return std::make_unique<SpheresNarrow>(options.precision, make_obb_tree(options, values));
}

}  // namespace collide
