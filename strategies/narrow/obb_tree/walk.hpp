#pragma once
// RAPID's walk of two OBB trees, shared by every tree-based narrow phase on host and device. The
// CPU's and the GPU's depth-first walks run walk_trees whole; the GPU's breadth-first and
// warp-cooperative walks run walk_step on one node pair at a time. All of them therefore test the
// same boxes and triangles with the same arithmetic, and differ only in the order of the pairs.
#include <cstdint>

#include "collide/error_bound.hpp"
#include "collide/leaf_test.hpp"
#include "collide/obb.hpp"
#include "collide/pose.hpp"

namespace collide {

/// An ObbForest seen through pointers, to host or device memory.
template <class T>
struct ObbForestView {
  const Mat3<T>* axes;
  const Vec3<T>* center;
  const Vec3<T>* half;
  const int32_t* left;
  const int32_t* right;
  const uint32_t* first;
  const uint32_t* count;
  const Triangle<T>* triangles;
  const int32_t* mesh_root;
  const uint32_t* mesh_first;  ///< mesh m's triangles: triangles [mesh_first[m], + mesh_count[m])
  const uint32_t* mesh_count;

  COLLIDE_HD_INLINE bool leaf(int32_t n) const { return left[n] < 0; }
  COLLIDE_HD_INLINE T size(int32_t n) const { return max_component(half[n]); }
  COLLIDE_HD_INLINE Obb<T> box(int32_t n) const { return {axes[n], center[n], half[n]}; }
};

/// How a candidate pair's trees meet: b's model frame in a's, and its rotation and scale apart
/// for the box test (the triangles move with the full affine map, as in all-triangles, so the
/// two strategies agree bit for bit on every triangle pair both test).
///
/// In the bounded modes (conservative, and the device's part of filtered and exact) a's boxes are
/// widened by `box_slack` and the triangle test by `triangle_slack` (collide/error_bound.hpp), so
/// that the walk never prunes nor misses a contact the exact oracle sees; both are 0 otherwise.
template <class T>
struct TreePairFrame {
  Affine<T> b_in_a;
  Mat3<T> rotation;
  T scale;
  T box_slack = T(0);
  T triangle_slack = T(0);
};

/// For poses that are similarities (`scale` their uniform scales).
template <class T>
COLLIDE_HD_INLINE TreePairFrame<T> tree_pair_frame(const Affine<double>& a, double a_scale, const Affine<double>& b,
                                                   double b_scale) {
  const Affine<double> rel = relative_affine(a, a_scale, b);
  const double scale = b_scale / a_scale;
  return {cast<T>(rel), cast<T>((1.0 / scale) * rel.linear), T(scale)};
}

/// The same, widened by the pair's error bound (meshes whose coordinates are at most `radius_a`
/// and `radius_b` in absolute value); meant for double.
template <class T>
COLLIDE_HD_INLINE TreePairFrame<T> bounded_tree_pair_frame(const Affine<double>& a, double a_scale,
                                                           const Affine<double>& b, double b_scale, double radius_a,
                                                           double radius_b) {
  TreePairFrame<T> w = tree_pair_frame<T>(a, a_scale, b, b_scale);
  const PairErrorBound e = pair_error_bound(a, a_scale, b, radius_a, radius_b);
  w.box_slack = T(box_slack(e));
  w.triangle_slack = T(conservative_slack(e));
  return w;
}

struct NodePair {
  int32_t a, b;
};

struct WalkCounts {
  uint64_t box_tests = 0;
  uint64_t triangle_tests = 0;
};

enum class StepResult { Disjoint, LeafMiss, Contact, Split };

/// What a walk does with a box pair and with a leaf pair: RAPID's 15-axis test, then the
/// triangle test up to the first contact, both widened by the frame's slacks where it has them.
/// The CPU's filtered and exact modes decide the leaves their own way (strategies/narrow_obb_tree.cpp).
template <class T>
struct RapidTests {
  COLLIDE_HD_INLINE bool disjoint(const Obb<T>& a, const Obb<T>& b, const TreePairFrame<T>& w) const {
    if (w.box_slack > T(0)) {
      const Obb<T> widened{a.axes, a.center, a.half + Vec3<T>{w.box_slack, w.box_slack, w.box_slack}};
      return obb_disjoint(widened, b, w.rotation, w.b_in_a.translation, w.scale);
    }
    return obb_disjoint(a, b, w.rotation, w.b_in_a.translation, w.scale);
  }
  COLLIDE_HD_INLINE bool leaf_contact(const Triangle<T>* a, uint32_t a_count, const Triangle<T>* b, uint32_t b_count,
                                      const TreePairFrame<T>& w, TriTest test, uint64_t& triangle_tests) const {
    return first_contact(a, a_count, b, b_count, w.b_in_a, test, triangle_tests, w.triangle_slack);
  }
};

/// Tests one node pair. On Split, `children` holds the two pairs to visit, the second first (a
/// stack pushes children[0] then children[1]): RAPID descends into the larger box, left child first.
template <class T, class Tests = RapidTests<T>>
COLLIDE_HD StepResult walk_step(const ObbForestView<T>& f, NodePair p, const TreePairFrame<T>& w, TriTest test,
                                WalkCounts& counts, NodePair (&children)[2], const Tests& tests = Tests{}) {
  ++counts.box_tests;
  if (tests.disjoint(f.box(p.a), f.box(p.b), w)) return StepResult::Disjoint;
  const bool leaf_a = f.leaf(p.a), leaf_b = f.leaf(p.b);
  if (leaf_a && leaf_b)
    return tests.leaf_contact(f.triangles + f.first[p.a], f.count[p.a], f.triangles + f.first[p.b], f.count[p.b], w,
                              test, counts.triangle_tests)
               ? StepResult::Contact
               : StepResult::LeafMiss;
  if (leaf_b || (!leaf_a && f.size(p.a) > w.scale * f.size(p.b))) {
    children[0] = {f.right[p.a], p.b};
    children[1] = {f.left[p.a], p.b};
  } else {
    children[0] = {p.a, f.right[p.b]};
    children[1] = {p.a, f.left[p.b]};
  }
  return StepResult::Split;
}

enum class WalkResult { NoContact, Contact, StackFull };

/// The depth-first walk from the roots of meshes a and b, stopping at the first contact. `stack`
/// has clear(), empty(), pop() and push(NodePair) -> false when full; a full stack ends the walk
/// undecided (StackFull) and the caller decides the pair another way. A stack of
/// depth(a) + depth(b) entries never fills: each descent leaves at most one sibling behind.
template <class T, class Stack, class Tests = RapidTests<T>>
COLLIDE_HD WalkResult walk_trees(const ObbForestView<T>& f, uint32_t mesh_a, uint32_t mesh_b, const TreePairFrame<T>& w,
                                 TriTest test, Stack& stack, WalkCounts& counts, const Tests& tests = Tests{}) {
  const int32_t root_a = f.mesh_root[mesh_a], root_b = f.mesh_root[mesh_b];
  if (root_a < 0 || root_b < 0) return WalkResult::NoContact;
  stack.clear();
  if (!stack.push({root_a, root_b})) return WalkResult::StackFull;
  while (!stack.empty()) {
    NodePair children[2];
    const StepResult r = walk_step(f, stack.pop(), w, test, counts, children, tests);
    if (r == StepResult::Contact) return WalkResult::Contact;
    if (r == StepResult::Split && !(stack.push(children[0]) && stack.push(children[1]))) return WalkResult::StackFull;
  }
  return WalkResult::NoContact;
}

}  // namespace collide
