#include "collide/bounds.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace collide {
namespace {

Aabb padded(Aabb box) {
  const double magnitude = std::max(max_abs(box.lo), max_abs(box.hi));
  const double pad = 4 * std::numeric_limits<double>::epsilon() * magnitude;
  box.lo = box.lo - Vec3<double>{pad, pad, pad};
  box.hi = box.hi + Vec3<double>{pad, pad, pad};
  return box;
}

}  // namespace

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
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Pose& pose = poses[i];
    const uint32_t mesh = geometry_->object_mesh[i];
    if (kind_ == BoundsKind::Cube) {
      // The largest singular value bounds how far any vertex can land from the mapped centroid.
      const MeshSphere& s = spheres_[mesh];
      const Vec3<double> c = pose.affine.apply(s.center);
      const double r = s.radius * pose.stretch;
      boxes[i] = padded({c - Vec3<double>{r, r, r}, c + Vec3<double>{r, r, r}});
    } else {
      const double inf = std::numeric_limits<double>::infinity();
      Aabb box{{inf, inf, inf}, {-inf, -inf, -inf}};
      for (const auto& t : geometry_->meshes[mesh])
        for (const auto& v : t.v) {
          const Vec3<double> w = pose.affine.apply(v);
          for (int k = 0; k < 3; ++k) {
            box.lo[k] = std::min(box.lo[k], w[k]);
            box.hi[k] = std::max(box.hi[k], w[k]);
          }
        }
      boxes[i] = padded(box);
    }
  }
}

}  // namespace collide
