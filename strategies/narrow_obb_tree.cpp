// narrow `obb-tree`: RAPID. Each mesh's OBB tree is walked against the other's in the first
// object's model frame: box pairs are tested with the 15-axis test, the larger box is split first,
// and leaf pairs go to the triangle test; a pair stops at its first contact. The walk is the one
// the GPU's per-thread strategy runs (collide/obb_walk.hpp), on a stack that grows, so deep,
// unbalanced trees cannot overflow it.
#include "collide/error.hpp"
#include "collide/obb_tree.hpp"
#include "cpu_strategies.hpp"

namespace collide {
namespace {

class GrowingStack {
 public:
  void clear() { entries_.clear(); }
  bool empty() const { return entries_.empty(); }
  bool push(NodePair p) {
    entries_.push_back(p);
    return true;
  }
  NodePair pop() {
    const NodePair p = entries_.back();
    entries_.pop_back();
    return p;
  }

 private:
  std::vector<NodePair> entries_;
};

template <class T>
class ObbTreeNarrow final : public NarrowPhase {
 public:
  explicit ObbTreeNarrow(TriTest test) : test_(test) {}

  void prepare(const SceneGeometry& geometry) override {
    geometry_ = &geometry;
    forest_ = build_forest<T>(geometry.meshes);
    counters_ = {};
  }

  void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    out.clear();
    const ObbForestView<T> forest = view_of(forest_);
    for (const Pair& pair : candidates) {
      const Pose& pa = poses[pair.i];
      const Pose& pb = poses[pair.j];
      if (!pa.similarity || !pb.similarity)
        throw UnsupportedError("narrow phase 'obb-tree' needs rigid poses with uniform scale");
      const TreePairFrame<T> frame = tree_pair_frame<T>(pa.affine, pa.scale, pb.affine, pb.scale);
      WalkCounts counts;
      const WalkResult r = walk_trees(forest, geometry_->object_mesh[pair.i], geometry_->object_mesh[pair.j], frame,
                                      test_, stack_, counts);
      counters_.add_pair(counts.box_tests, counts.triangle_tests);
      if (r == WalkResult::Contact) out.push_back(pair);
    }
  }

  NarrowCounters counters() const override { return counters_; }

 private:
  TriTest test_;
  const SceneGeometry* geometry_ = nullptr;
  ObbForest<T> forest_;
  GrowingStack stack_;
  NarrowCounters counters_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_obb_tree(const StrategyOptions& options) {
  // Its box tests prune in floating point without a proven bound: an exact leaf test behind
  // them would not make the answer exact.
  if (options.precision != Precision::Float && options.precision != Precision::Double)
    throw UnsupportedError("narrow phase 'obb-tree' has no " + std::string(to_string(options.precision)) +
                           " mode; use --narrow all-triangles --precision " + std::string(to_string(options.precision)));
  if (options.precision == Precision::Float) return std::make_unique<ObbTreeNarrow<float>>(options.triangle_test);
  return std::make_unique<ObbTreeNarrow<double>>(options.triangle_test);
}

}  // namespace collide
