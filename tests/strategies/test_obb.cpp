// OBB trees and the box test: structure of the built trees, and conservativeness of the 15-axis
// test against the triangles the boxes hold.
#include <gtest/gtest.h>

#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/tri_tri.hpp"
#include "generators/meshes.hpp"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

// Triangles of the subtree under `node`, as indices into tree.triangles.
template <class T>
std::vector<uint32_t> subtree_triangles(const ObbTree<T>& tree, int32_t node) {
  std::vector<uint32_t> out;
  std::vector<int32_t> stack{node};
  while (!stack.empty()) {
    const auto& n = tree.nodes[stack.back()];
    stack.pop_back();
    if (n.leaf()) {
      for (uint32_t t = n.first; t < n.first + n.count; ++t) out.push_back(t);
    } else {
      stack.push_back(n.left);
      stack.push_back(n.right);
    }
  }
  return out;
}

bool inside(const Obb<double>& box, Vec3<double> p) {
  const Vec3<double> local = transpose_mul(box.axes, p - box.center);
  for (int k = 0; k < 3; ++k)
    if (std::fabs(local[k]) > box.half[k]) return false;
  return true;
}

TEST(ObbTree, EveryBoxHoldsItsTrianglesAndLeavesPartitionTheMesh) {
  for (const Mesh& mesh :
       {make_uv_sphere(500, 1.0), make_torus(300, 2.0, 0.5), make_blob(400, 1.0, 0.5, 7), make_cube(1.0)}) {
    const ObbTree<double> tree = build_obb_tree(mesh);
    ASSERT_EQ(tree.triangles.size(), mesh.size());
    std::vector<int> seen(mesh.size(), 0);
    for (std::size_t n = 0; n < tree.nodes.size(); ++n) {
      const auto& node = tree.nodes[n];
      for (uint32_t t : subtree_triangles(tree, int32_t(n)))
        for (const auto& v : tree.triangles[t].v) ASSERT_TRUE(inside(node.box, v)) << "node " << n;
      if (node.leaf()) {
        ASSERT_EQ(node.count, 1u);  // RAPID's one triangle per leaf
        ++seen[tree.source_index[node.first]];
        const auto& a = tree.triangles[node.first];
        const auto& b = mesh[tree.source_index[node.first]];
        ASSERT_TRUE(a.v[0] == b.v[0] && a.v[1] == b.v[1] && a.v[2] == b.v[2]);
      }
      // Axes are orthonormal and right-handed.
      const Mat3<double> g = transpose(node.box.axes) * node.box.axes;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) ASSERT_NEAR(g(r, c), r == c ? 1.0 : 0.0, 1e-12);
      ASSERT_GT(dot(cross(node.box.axes.column(0), node.box.axes.column(1)), node.box.axes.column(2)), 0.0);
    }
    for (int count : seen) ASSERT_EQ(count, 1);
    EXPECT_LE(tree.depth, 4 * std::size_t(std::log2(double(mesh.size())) + 2));  // mean splits stay near balanced
  }
}

TEST(ObbTree, DegenerateMeshesBuild) {
  // All triangles in one plane, all collapsed to one point, and one triangle: boxes of zero extent.
  Mesh flat, point, single{{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}};
  for (int k = 0; k < 16; ++k) {
    flat.push_back({{{double(k), 0, 0}, {double(k) + 1, 0, 0}, {double(k), 1, 0}}});
    point.push_back({{{1, 2, 3}, {1, 2, 3}, {1, 2, 3}}});
  }
  for (const Mesh& mesh : {flat, point, single}) {
    const ObbTree<double> tree = build_obb_tree(mesh);
    EXPECT_EQ(tree.triangles.size(), mesh.size());
    for (uint32_t t : subtree_triangles(tree, 0))
      for (const auto& v : tree.triangles[t].v) EXPECT_TRUE(inside(tree.nodes[0].box, v));
  }
}

// The 15-axis test may say "overlap" for boxes that do not (it is a filter), but it must never
// say "disjoint" while triangles inside the two boxes intersect.
template <class T>
void check_conservative(uint64_t seed) {
  const Mesh mesh_a = make_blob(24, 1.0, 0.6, seed % 97), mesh_b = make_torus(24, 1.0, 0.4);
  const ObbTree<T> a = convert_tree<T>(build_obb_tree(mesh_a)), b = convert_tree<T>(build_obb_tree(mesh_b));
  std::size_t contacts = 0, disjoint = 0, tested = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const double angle = 6.283185307179586 * uniform(seed, trial, 0);
    const Vec3<double> axis{normal(seed, trial, 1), normal(seed, trial, 3), normal(seed, trial, 5)};
    const Vec3<double> u = (1.0 / std::sqrt(dot(axis, axis))) * axis;
    // Rodrigues' rotation about u.
    const double c = std::cos(angle), s = std::sin(angle);
    const Mat3<double> r{{{c + u.x * u.x * (1 - c), u.x * u.y * (1 - c) - u.z * s, u.x * u.z * (1 - c) + u.y * s},
                          {u.y * u.x * (1 - c) + u.z * s, c + u.y * u.y * (1 - c), u.y * u.z * (1 - c) - u.x * s},
                          {u.z * u.x * (1 - c) - u.y * s, u.z * u.y * (1 - c) + u.x * s, c + u.z * u.z * (1 - c)}}};
    const double scale = 0.5 + uniform(seed, trial, 7);
    const Vec3<double> t{2.5 * (uniform(seed, trial, 8) - 0.5), 2.5 * (uniform(seed, trial, 9) - 0.5),
                         2.5 * (uniform(seed, trial, 10) - 0.5)};
    const Affine<T> b_in_a = cast<T>(Affine<double>{scale * r, t});
    const Mat3<T> rotation = cast<T>(r);
    for (std::size_t na = 0; na < a.nodes.size(); na += 3)
      for (std::size_t nb = 0; nb < b.nodes.size(); nb += 3) {
        bool touching = false;
        for (uint32_t ta : subtree_triangles(a, int32_t(na))) {
          for (uint32_t tb : subtree_triangles(b, int32_t(nb)))
            if (triangles_intersect_sat(a.triangles[ta], b_in_a.apply(b.triangles[tb]))) {
              touching = true;
              break;
            }
          if (touching) break;
        }
        const bool separated = obb_disjoint(a.nodes[na].box, b.nodes[nb].box, rotation, b_in_a.translation, T(scale));
        ++tested;
        contacts += touching;
        disjoint += separated;
        ASSERT_FALSE(touching && separated) << "trial " << trial << " nodes " << na << ", " << nb;
      }
  }
  // Both outcomes must be common for the check to mean anything.
  EXPECT_GT(contacts, tested / 20);
  EXPECT_GT(disjoint, tested / 20);
}

TEST(ObbTest, ConservativeInDouble) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  check_conservative<double>(seed);
}

TEST(ObbTest, ConservativeInFloat) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  check_conservative<float>(seed);
}

TEST(ObbTest, SeparatedAndTouchingBoxes) {
  const Obb<double> unit{Mat3<double>::identity(), {0, 0, 0}, {1, 1, 1}};
  const Mat3<double> id = Mat3<double>::identity();
  EXPECT_TRUE(obb_disjoint(unit, unit, id, Vec3<double>{2.5, 0, 0}, 1.0));
  EXPECT_FALSE(obb_disjoint(unit, unit, id, Vec3<double>{2.0, 0, 0}, 1.0));  // faces touch
  EXPECT_FALSE(obb_disjoint(unit, unit, id, Vec3<double>{1.0, 1.0, 1.0}, 1.0));
  // Rotated 45 degrees about z: the corner reaches sqrt(2) along x.
  const double h = std::sqrt(0.5);
  const Mat3<double> rz{{{h, -h, 0}, {h, h, 0}, {0, 0, 1}}};
  EXPECT_TRUE(obb_disjoint(unit, unit, rz, Vec3<double>{1 + std::sqrt(2.0) + 0.01, 0, 0}, 1.0));
  EXPECT_FALSE(obb_disjoint(unit, unit, rz, Vec3<double>{1 + std::sqrt(2.0) - 0.01, 0, 0}, 1.0));
}

}  // namespace
}  // namespace collide
