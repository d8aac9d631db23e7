// narrow `obb-tree`: RAPID. Each mesh's OBB tree is walked against the other's in the first
// object's model frame: box pairs are tested with the 15-axis test, the larger box is split first,
// and leaf pairs go to the triangle test; a pair stops at its first contact. The walk keeps an
// explicit stack so that deep, unbalanced trees cannot overflow the call stack.
#include <stdexcept>

#include "collide/error.hpp"
#include "collide/obb_tree.hpp"
#include "collide/pose.hpp"
#include "collide/leaf_test.hpp"
#include "cpu_strategies.hpp"

namespace collide {
namespace {

template <class T>
class ObbTreeNarrow final : public NarrowPhase {
 public:
  explicit ObbTreeNarrow(TriTest test) : test_(test) {}

  void prepare(const SceneGeometry& geometry) override {
    geometry_ = &geometry;
    trees_.clear();
    for (const Mesh& mesh : geometry.meshes) trees_.push_back(convert_tree<T>(build_obb_tree(mesh)));
    counters_ = {};
  }

  void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    out.clear();
    for (const Pair& pair : candidates) {
      const Pose& pa = poses[pair.i];
      const Pose& pb = poses[pair.j];
      if (!pa.similarity || !pb.similarity)
        throw UnsupportedError("narrow phase 'obb-tree' needs rigid poses with uniform scale");
      // Triangles move with the same affine map as in all-triangles, so both agree bit for bit
      // on every triangle pair they test; the boxes use its rotation and scale apart.
      const Affine<double> rel = relative_affine(pa, pb);
      const double scale = pb.scale / pa.scale;
      Walk walk{trees_[geometry_->object_mesh[pair.i]], trees_[geometry_->object_mesh[pair.j]],
                cast<T>(rel), cast<T>((1.0 / scale) * rel.linear), T(scale)};
      if (contact(walk)) out.push_back(pair);
    }
  }

  NarrowCounters counters() const override { return counters_; }

 private:
  struct Walk {
    const ObbTree<T>& a;
    const ObbTree<T>& b;
    Affine<T> b_in_a;
    Mat3<T> rotation;
    T scale;
  };

  bool contact(const Walk& w) {
    if (w.a.nodes.empty() || w.b.nodes.empty()) return false;
    stack_.clear();
    stack_.push_back({0, 0});
    while (!stack_.empty()) {
      const auto [ia, ib] = stack_.back();
      stack_.pop_back();
      const ObbNode<T>& na = w.a.nodes[ia];
      const ObbNode<T>& nb = w.b.nodes[ib];
      ++counters_.box_tests;
      if (obb_disjoint(na.box, nb.box, w.rotation, w.b_in_a.translation, w.scale)) continue;
      if (na.leaf() && nb.leaf()) {
        if (first_contact(&w.a.triangles[na.first], na.count, &w.b.triangles[nb.first], nb.count, w.b_in_a, test_,
                          counters_.triangle_tests))
          return true;
        continue;
      }
      // RAPID descends into the larger box; right child pushed first so the left is visited first.
      if (nb.leaf() || (!na.leaf() && na.size() > w.scale * nb.size())) {
        stack_.push_back({na.right, ib});
        stack_.push_back({na.left, ib});
      } else {
        stack_.push_back({ia, nb.right});
        stack_.push_back({ia, nb.left});
      }
    }
    return false;
  }

  TriTest test_;
  const SceneGeometry* geometry_ = nullptr;
  std::vector<ObbTree<T>> trees_;
  std::vector<std::pair<int32_t, int32_t>> stack_;
  NarrowCounters counters_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_obb_tree(const StrategyOptions& options) {
  if (options.precision == Precision::Float) return std::make_unique<ObbTreeNarrow<float>>(options.triangle_test);
  return std::make_unique<ObbTreeNarrow<double>>(options.triangle_test);
}

}  // namespace collide
