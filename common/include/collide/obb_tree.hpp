#pragma once
// RAPID's OBB tree: built once per mesh on the host, in double, then converted to the precision a
// strategy computes in. Nodes and triangles are flat arrays (root first, triangles in leaf order)
// so that the same layout can be uploaded to the device.
#include <cstdint>
#include <vector>

#include "collide/obb.hpp"
#include "collide/scene.hpp"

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
  std::vector<ObbNode<T>> nodes;        ///< nodes[0] is the root; empty for an empty mesh
  std::vector<Triangle<T>> triangles;   ///< in leaf order
  std::vector<uint32_t> source_index;   ///< triangles[k] is mesh triangle source_index[k]
  std::size_t depth = 0;                ///< levels from the root to the deepest leaf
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

}  // namespace collide
