#include "census.hpp"

#include <algorithm>
#include <string>

#include "collide/error.hpp"
#include "collide/pose.hpp"

namespace collide {
namespace {

std::variant<LeafMeshes<float>, LeafMeshes<double>> meshes_in(Precision precision, const SceneGeometry& geometry) {
  if (precision == Precision::Float) return LeafMeshes<float>(geometry.meshes);
  if (precision == Precision::Double) return LeafMeshes<double>(geometry.meshes);
  throw UnsupportedError("census: walks in float or double, not " + std::string(to_string(precision)));
}

}  // namespace

CensusWalk::CensusWalk(const SceneGeometry& geometry, Precision precision, TriTest test)
    : geometry_(geometry), test_(test), meshes_(meshes_in(precision, geometry)) {}

void CensusWalk::add_frame(std::span<const Pose> poses, std::span<const Pair> candidates) {
  std::visit(
      [&]<class T>(const LeafMeshes<T>& meshes) {
        for (const Pair& p : candidates) {
          const uint32_t ma = geometry_.object_mesh[p.i], mb = geometry_.object_mesh[p.j];
          const auto& a = meshes.triangles[ma];
          const auto& b = meshes.triangles[mb];
          if (a.empty()) continue;
          const LeafCensus c = census_of_leaves(meshes.boxes[ma], meshes.triangle_boxes[ma].data(), a.data(),
                                                uint32_t(a.size()), b.data(), uint32_t(b.size()),
                                                cast<T>(relative_affine(poses[p.i], poses[p.j])), test_, T(0));
          census_.sums.add(c);
          census_.colliding += c.contact;
          census_.max_walk_tests = std::max(census_.max_walk_tests, c.walk_box_tests + c.walk_full_tests);
        }
      },
      meshes_);
  census_.candidates += candidates.size();
  ++census_.frames;
}

}  // namespace collide
