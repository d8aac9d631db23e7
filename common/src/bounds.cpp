#include "collide/bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace collide {

MeshSphere bounding_sphere(const Mesh& mesh) {
  // As V-Collide: the mean of the vertices as listed by the triangles, and the farthest vertex.
  Vec3<double> sum{0, 0, 0};
  for (const auto& t : mesh)
    for (const auto& v : t.v) sum = sum + v;
  const double count = 3.0 * double(std::max<std::size_t>(mesh.size(), 1));
  const Vec3<double> center = (1.0 / count) * sum;
  double radius2 = 0;
  for (const auto& t : mesh)
    for (const auto& v : t.v) radius2 = std::max(radius2, dot(v - center, v - center));
  return {center, std::sqrt(radius2)};
}

BoxBuilder::BoxBuilder(const SceneGeometry& geometry, BoundsKind kind) : geometry_(&geometry), kind_(kind) {
  spheres_.reserve(geometry.meshes.size());
  for (const Mesh& mesh : geometry.meshes) spheres_.push_back(bounding_sphere(mesh));
}

void BoxBuilder::build(std::span<const Pose> poses, std::vector<Aabb>& boxes) const {
  boxes.resize(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) boxes[i] = box_of(i, poses[i]);
}

Aabb BoxBuilder::box_of(std::size_t object, const Pose& pose) const {
  const uint32_t mesh = geometry_->object_mesh[object];
  if (kind_ == BoundsKind::Cube) return cube_box(pose.affine, pose.stretch, spheres_[mesh]);
  const Mesh& m = geometry_->meshes[mesh];
  return tight_box(pose.affine, m.data(), m.size());
}

std::vector<double> mesh_radii(const std::vector<Mesh>& meshes) {
  std::vector<double> radii;
  for (const Mesh& mesh : meshes) {
    double radius = 0;
    for (const auto& t : mesh)
      for (const auto& v : t.v) radius = std::fmax(radius, max_abs(v));
    radii.push_back(radius);
  }
  return radii;
}

}  // namespace collide
