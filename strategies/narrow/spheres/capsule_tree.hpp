#pragma once
// An analytic capsule against a triangle mesh by the mesh's OBB tree (obb_tree/tree.hpp, the trees
// obb-tree walks): the walk descends only into nodes whose box the capsule's segment comes within
// `reach` of, and decides the leaves' triangles by the same per-triangle tests as the loop over
// the whole mesh (capsule_contact.hpp). A pair's answer is therefore the loop's as long as no
// pruned triangle passes its test: `reach` exceeds the capsule's radius in the tree's frame by a
// margin far above the rounding of the box test, of the triangle tests and of the moves between
// frames, so every triangle a test could find met lies in a box the walk enters.
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "collide/obb.hpp"
#include "collide/scene.hpp"
#include "strategies/narrow/obb_tree/walk.hpp"
#include "strategies/narrow/spheres/capsule_contact.hpp"

namespace collide {

/// A capsule's segment in a mesh's model frame, and how near it a triangle must come (model units)
/// for the triangle test to find it met.
struct ModelSegment {
  Vec3<double> a, b;
  double reach;
};

/// The reach's margin over the radius, relative to the coordinates' magnitude: billions of ulps
/// above the rounding it covers, while a millionth of the scene's size costs the pruning nothing.
inline constexpr double kCapsuleReachMargin = 1e-6;

/// Double: the capsule the triangle tests see, already in the model frame (capsule_in_model_frame);
/// `mesh_radius` bounds the mesh's coordinates. Only the tests' own rounding is to be covered.
inline ModelSegment model_segment_double(const WorldCapsule& model, double mesh_radius) {
  const double magnitude = max_abs(model.a) + max_abs(model.b) + model.radius + mesh_radius;
  return {model.a, model.b, model.radius + kCapsuleReachMargin * magnitude};
}

/// Filtered and exact: the capsule in world coordinates, which the exact test meets with triangles
/// moved into the world in double. A world distance d is at most d / s_min in the model frame (s_min
/// the pose's least singular value, bounded below by Gershgorin's circles on L^T L: a "similarity"
/// pose is one only within a tolerance), and the margin covers the vertices' and the segment's
/// rounding in the moves. No bound (a pose far from a similarity): reach is infinite, nothing pruned.
inline ModelSegment model_segment_exact(const WorldCapsule& world, const Affine<double>& pose, double mesh_radius) {
  const Mat3<double>& l = pose.linear;
  const Mat3<double> gram = transpose(l) * l;
  double least = std::numeric_limits<double>::infinity(), trace = 0;
  for (int i = 0; i < 3; ++i) {
    double off = 0;
    for (int j = 0; j < 3; ++j)
      if (j != i) off += std::fabs(gram(i, j));
    least = std::fmin(least, gram(i, i) - off);
    trace += gram(i, i);
  }
  least -= 1e-12 * trace;  // the Gram matrix's own rounding
  const Mat3<double> to_model = inverse(l);
  const Vec3<double> a = to_model * (world.a - pose.translation), b = to_model * (world.b - pose.translation);
  if (!(least > 0)) return {a, b, std::numeric_limits<double>::infinity()};
  const double s_min = std::sqrt(least);
  const double world_magnitude = max_abs(world.a) + max_abs(world.b) + world.radius + max_abs(pose.translation);
  const double magnitude = max_abs(a) + max_abs(b) + mesh_radius + world_magnitude / s_min;
  return {a, b, world.radius / s_min + kCapsuleReachMargin * magnitude};
}

/// Whether segment [p0, p1] stays farther than `reach` from box b: it misses the box grown by
/// `reach` along each of its axes (which holds the points within `reach` of it). The segment-box
/// separating axes in the box's frame: its three faces and the segment's direction across each.
inline bool segment_clear_of_box(Vec3<double> p0, Vec3<double> p1, const Obb<double>& b, double reach) {
  const Vec3<double> m = transpose_mul(b.axes, 0.5 * (p0 + p1) - b.center);
  const Vec3<double> h = transpose_mul(b.axes, 0.5 * (p1 - p0));
  const Vec3<double> e = b.half + Vec3<double>{reach, reach, reach};
  const Vec3<double> ah = abs(h);
  for (int k = 0; k < 3; ++k)
    if (std::fabs(m[k]) > e[k] + ah[k]) return true;
  for (int k = 0; k < 3; ++k) {
    const int u = (k + 1) % 3, w = (k + 2) % 3;
    if (std::fabs(m[u] * h[w] - m[w] * h[u]) > e[u] * ah[w] + e[w] * ah[u]) return true;
  }
  return false;
}

/// A walk's room and counts, one per thread.
struct CapsuleWalk {
  std::vector<int32_t> stack;
  uint64_t box_tests = 0;       ///< nodes whose box was tested
  uint64_t triangle_tests = 0;  ///< triangles tested in full (past their own box test)
};

/// The walk down the tree rooted at `root` (-1: an empty mesh): true at the first leaf triangle
/// for which leaf(triangle, walk.triangle_tests) holds.
template <class Leaf>
bool walk_capsule_tree(const ObbForestView<double>& f, int32_t root, const ModelSegment& s, CapsuleWalk& walk,
                       const Leaf& leaf) {
  if (root < 0) return false;
  walk.stack.clear();
  walk.stack.push_back(root);
  while (!walk.stack.empty()) {
    const int32_t n = walk.stack.back();
    walk.stack.pop_back();
    ++walk.box_tests;
    if (segment_clear_of_box(s.a, s.b, f.box(n), s.reach)) continue;
    if (f.leaf(n)) {
      for (uint32_t k = f.first[n]; k < f.first[n] + f.count[n]; ++k)
        if (leaf(f.triangles[k], walk.triangle_tests)) return true;
      continue;
    }
    walk.stack.push_back(f.right[n]);
    walk.stack.push_back(f.left[n]);
  }
  return false;
}

/// capsule_meets_mesh_double by the mesh's tree: the capsule in the model frame, `mesh_radius` the
/// mesh's largest absolute coordinate.
inline bool capsule_meets_tree_double(const WorldCapsule& c, const ObbForestView<double>& f, int32_t root,
                                      double mesh_radius, CapsuleWalk& walk) {
  const SegmentBox box(c.a, c.b, c.radius);
  return walk_capsule_tree(f, root, model_segment_double(c, mesh_radius), walk,
                           [&](const Triangle<double>& t, uint64_t& tested) {
                             return capsule_meets_mesh_triangle_double(c, box, t, tested);
                           });
}

/// capsule_meets_mesh_exactly by the mesh's tree: the capsule in world coordinates, the mesh under
/// `pose`.
inline bool capsule_meets_tree_exactly(const WorldCapsule& c, const ObbForestView<double>& f, int32_t root,
                                       const Affine<double>& pose, double mesh_radius, CapsuleWalk& walk) {
  const SegmentBox box = exact_capsule_box(c);
  return walk_capsule_tree(f, root, model_segment_exact(c, pose, mesh_radius), walk,
                           [&](const Triangle<double>& t, uint64_t& tested) {
                             return capsule_meets_mesh_triangle_exactly(c, box, pose, t, tested);
                           });
}

}  // namespace collide
