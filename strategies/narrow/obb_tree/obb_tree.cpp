// narrow `obb-tree`: RAPID. Each mesh's OBB tree is walked against the other's in the first
// object's model frame: box pairs are tested with the 15-axis test, the larger box is split first,
// and leaf pairs go to the triangle test; a pair stops at its first contact. The walk is the one
// the GPU's per-thread strategy runs (collide/obb_walk.hpp), on a stack that grows, so deep,
// unbalanced trees cannot overflow it. The candidates are spread over threads (--threads), each
// with its own stack; the hits come in candidate order for any thread count.
//
// Precisions: float and double; and in double, with every box widened by the pair's error bound
// (collide/error_bound.hpp) so that no box pair holding a contact the oracle sees is pruned, the
// leaves decided by the conservative triangle test (`conservative`), by it and then the exact
// predicates on what it cannot prove apart (`filtered`), or by the exact predicates alone
// (`exact`): the oracle's answers at a tree walk's cost.
#include <cmath>
#include <type_traits>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/error_bound.hpp"
#include "collide/exact.hpp"
#include "strategies/cpu_strategies.hpp"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "strategies/parallel.hpp"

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

/// The leaves in the filtered and exact modes: the conservative test (the frame's slack) proves
/// apart what it can (filtered), and exact predicates on the world coordinates decide the rest
/// (the oracle's coordinates: the same double poses applied to the same model triangles). The
/// boxes are RapidTests', widened by the frame's slack.
struct ExactLeaves : RapidTests<double> {
  bool filtered;
  const Affine<double>* a_pose;
  const Affine<double>* b_pose;
  uint64_t* escalated;

  bool leaf_contact(const Triangle<double>* a, uint32_t a_count, const Triangle<double>* b, uint32_t b_count,
                    const TreePairFrame<double>& w, TriTest, uint64_t& triangle_tests) const {
    for (uint32_t j = 0; j < b_count; ++j) {
      const Triangle<double> moved = w.b_in_a.apply(b[j]);
      for (uint32_t i = 0; i < a_count; ++i) {
        ++triangle_tests;
        if (filtered && !triangle_contact(a[i], moved, TriTest::Sat, w.triangle_slack)) continue;  // proven apart
        ++*escalated;
        if (exact_triangles_intersect(a_pose->apply(a[i]), b_pose->apply(b[j]))) return true;
      }
    }
    return false;
  }
};

template <class T>
class ObbTreeNarrow final : public HostNarrowPhase {
 public:
  ObbTreeNarrow(TriTest test, Precision mode, int threads) : test_(test), mode_(mode), threads_(threads) {}

  void prepare(const SceneGeometry& geometry) override {
    geometry_ = &geometry;
    forest_ = build_forest<T>(geometry.meshes);
    radius_ = mesh_radii(geometry.meshes);
    threads_state_.assign(std::size_t(threads_), {});
  }

  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    const ObbForestView<T> forest = view_of(forest_);
    parallel::decide_pairs(candidates, threads_state_, hits_, out,
                           [&](ThreadState& state, const Pair& pair) { return decide(forest, poses, pair, state); });
  }

  NarrowCounters counters() const override { return parallel::summed_counters(threads_state_); }

  const ObbForest<T>& forest() const { return forest_; }

 private:
  /// A thread's own: its walk's stack and its share of the counters, on cache lines of its own.
  struct alignas(64) ThreadState {
    GrowingStack stack;
    NarrowCounters counters;
  };

  bool decide(const ObbForestView<T>& forest, std::span<const Pose> poses, const Pair& pair, ThreadState& state) const {
    const Pose& pa = poses[pair.i];
    const Pose& pb = poses[pair.j];
    if (!pa.similarity || !pb.similarity)
      throw UnsupportedError("narrow phase 'obb-tree' needs rigid poses with uniform scale");
    const uint32_t ma = geometry_->object_mesh[pair.i], mb = geometry_->object_mesh[pair.j];
    const bool bounded = mode_ != Precision::Double && mode_ != Precision::Float;
    const TreePairFrame<T> frame = bounded ? bounded_tree_pair_frame<T>(pa.affine, pa.scale, pb.affine, pb.scale,
                                                                        radius_[ma], radius_[mb])
                                           : tree_pair_frame<T>(pa.affine, pa.scale, pb.affine, pb.scale);
    WalkCounts counts;
    WalkResult r;
    if constexpr (std::is_same_v<T, double>) {
      if (mode_ == Precision::Filtered || mode_ == Precision::Exact) {
        ExactLeaves leaves;
        leaves.filtered = mode_ == Precision::Filtered;
        leaves.a_pose = &pa.affine;
        leaves.b_pose = &pb.affine;
        leaves.escalated = &state.counters.escalated_tests;
        r = walk_trees(forest, ma, mb, frame, test_, state.stack, counts, leaves);
      } else {
        r = walk_trees(forest, ma, mb, frame, test_, state.stack, counts);
      }
    } else {
      r = walk_trees(forest, ma, mb, frame, test_, state.stack, counts);
    }
    state.counters.add_pair(counts.box_tests, counts.triangle_tests);
    return r == WalkResult::Contact;
  }

  TriTest test_;
  Precision mode_;  // Float, Double, or a bounded mode (Conservative, Filtered, Exact) in double
  int threads_;
  const SceneGeometry* geometry_ = nullptr;
  ObbForest<T> forest_;
  std::vector<double> radius_;  // largest absolute coordinate of each mesh
  std::vector<ThreadState> threads_state_;
  std::vector<uint8_t> hits_;
};

}  // namespace

const ObbForest<double>& obb_tree_forest(const NarrowPhase& obb_tree) {
  return dynamic_cast<const ObbTreeNarrow<double>&>(obb_tree).forest();
}

std::unique_ptr<NarrowPhase> make_obb_tree(const StrategyOptions& options, const OptionValues& values) {
  const int threads = threads_of(values);
  if (options.precision == Precision::Float)
    return std::make_unique<ObbTreeNarrow<float>>(options.triangle_test, Precision::Float, threads);
  return std::make_unique<ObbTreeNarrow<double>>(options.triangle_test, options.precision, threads);
}

}  // namespace collide
