#pragma once
// RAPID's OBB tree: built once per mesh on the host, in double, then converted to the precision a
// strategy computes in. Nodes and triangles are flat arrays (root first, triangles in leaf order)
// so that the same layout can be uploaded to the device.
#include <cstdint>
#include <vector>

#include "collide/obb.hpp"
#include "collide/scene.hpp"
#include "strategies/narrow/obb_tree/walk.hpp"

namespace collide {

template <class T>
struct ObbNode {
  Obb<T> box;
  int32_t left = -1;  ///< child node indices; -1 marks a leaf
  int32_t right = -1;
  uint32_t first = 0;  ///< leaf: triangles [first, first + count) of ObbTree::triangles
  uint32_t count = 0;
  COLLIDE_HD_INLINE bool leaf() const { return left < 0; }
  COLLIDE_HD_INLINE T size() const { return max_component(box.half); }
};

template <class T>
struct ObbTree {
  std::vector<ObbNode<T>> nodes;       ///< nodes[0] is the root; empty for an empty mesh
  std::vector<Triangle<T>> triangles;  ///< in leaf order
  std::vector<uint32_t> source_index;  ///< triangles[k] is mesh triangle source_index[k]
  std::size_t depth = 0;               ///< levels from the root to the deepest leaf
};

struct ObbBuildOptions {
  uint32_t leaf_size = 1;  ///< RAPID puts one triangle in each leaf
};

/// Fits each node's box to the covariance of its triangles (area-weighted, as RAPID), splits at the
/// mean of the triangle centroids along the major axis, and at the median when the mean leaves one
/// side empty. Boxes are padded by a few ulps of their coordinates so rounding cannot shrink them.
ObbTree<double> build_obb_tree(const Mesh& mesh, const ObbBuildOptions& options = {});

/// The same tree in another precision, boxes re-padded for that precision's rounding.
template <class T>
ObbTree<T> convert_tree(const ObbTree<double>& tree);

/// Every mesh's tree back to back as a structure of arrays, the layout the device reads (each
/// warp loads one field of many nodes at once) and the CPU walk shares. Node and triangle indices
/// are global; mesh m's root is mesh_root[m], -1 for an empty mesh.
template <class T>
struct ObbForest {
  std::vector<Mat3<T>> axes;
  std::vector<Vec3<T>> center, half;
  std::vector<int32_t> left, right;  ///< -1 marks a leaf
  std::vector<uint32_t> first, count;
  std::vector<Triangle<T>> triangles;  ///< in leaf order, mesh after mesh
  std::vector<int32_t> mesh_root;
  std::vector<uint32_t> mesh_first, mesh_count;  ///< each mesh's triangles
  std::vector<std::size_t> mesh_depth;           ///< levels of each mesh's tree
};

template <class T>
ObbForestView<T> view_of(const ObbForest<T>& f) {
  return {f.axes.data(),      f.center.data(),     f.half.data(),      f.left.data(),
          f.right.data(),     f.first.data(),      f.count.data(),     f.triangles.data(),
          f.mesh_root.data(), f.mesh_first.data(), f.mesh_count.data()};
}

template <class T>
ObbForest<T> flatten(const std::vector<ObbTree<T>>& trees);

/// Trees in precision T for every mesh of a scene, flattened.
template <class T>
ObbForest<T> build_forest(const std::vector<Mesh>& meshes, const ObbBuildOptions& options = {});

}  // namespace collide
