#pragma once
// The meshes as the host's all-triangles walks read them (first_contact_in_box): each mesh's
// triangles rounded to T, each triangle's box and the mesh's box, made once per scene.
#include <cstdint>
#include <vector>

#include "collide/leaf_test.hpp"
#include "collide/scene.hpp"

namespace collide {

template <class T>
struct LeafMeshes {
  std::vector<std::vector<Triangle<T>>> triangles;
  std::vector<std::vector<TriangleBox<T>>> triangle_boxes;  ///< each triangle's, per mesh
  std::vector<TriangleBox<T>> boxes;  ///< each mesh's, in T: a row of b's triangles outside it is settled at once

  LeafMeshes() = default;
  explicit LeafMeshes(const std::vector<Mesh>& meshes) {
    for (const Mesh& mesh : meshes) {
      std::vector<Triangle<T>>& converted = triangles.emplace_back();
      converted.reserve(mesh.size());
      for (const auto& t : mesh) converted.push_back(cast<T>(t));
      boxes.push_back(converted.empty() ? TriangleBox<T>(Triangle<T>{})
                                        : box_of(converted.data(), uint32_t(converted.size())));
      std::vector<TriangleBox<T>>& each = triangle_boxes.emplace_back();
      for (const auto& t : converted) each.emplace_back(t);
    }
  }
};

}  // namespace collide
