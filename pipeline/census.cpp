#include "census.hpp"

#include <algorithm>

#include "collide/error.hpp"
#include "collide/pose.hpp"

namespace collide {
namespace {

/// The meshes in T with their boxes, as AllTriangles prepares them.
template <class T>
struct MeshesIn {
  std::vector<std::vector<Triangle<T>>> triangles;
  std::vector<std::vector<TriangleBox<T>>> boxes;
  std::vector<TriangleBox<T>> all;
  explicit MeshesIn(const SceneGeometry& geometry) {
    for (const Mesh& mesh : geometry.meshes) {
      auto& converted = triangles.emplace_back();
      auto& each = boxes.emplace_back();
      for (const auto& t : mesh) {
        converted.push_back(cast<T>(t));
        each.emplace_back(converted.back());
      }
      all.push_back(converted.empty() ? TriangleBox<T>(Triangle<T>{}) : box_of(converted.data(), uint32_t(converted.size())));
    }
  }
};

template <class T>
void add_frame(const SceneGeometry& geometry, std::span<const Pose> poses, std::span<const Pair> candidates, TriTest test,
               WalkCensus& census) {
  const MeshesIn<T> meshes(geometry);
  for (const Pair& p : candidates) {
    const uint32_t ma = geometry.object_mesh[p.i], mb = geometry.object_mesh[p.j];
    const auto& a = meshes.triangles[ma];
    const auto& b = meshes.triangles[mb];
    if (a.empty()) continue;
    const LeafCensus c = census_of_leaves(meshes.all[ma], meshes.boxes[ma].data(), a.data(), uint32_t(a.size()), b.data(),
                                          uint32_t(b.size()), cast<T>(relative_affine(poses[p.i], poses[p.j])), test, T(0));
    census.sums.add(c);
    census.colliding += c.contact;
    census.max_walk_tests = std::max(census.max_walk_tests, c.walk_box_tests + c.walk_full_tests);
  }
  census.candidates += candidates.size();
  ++census.frames;
}

}  // namespace

void add_frame_census(const SceneGeometry& geometry, std::span<const Pose> poses, std::span<const Pair> candidates,
                      Precision precision, TriTest test, WalkCensus& census) {
  if (precision == Precision::Float) return add_frame<float>(geometry, poses, candidates, test, census);
  if (precision == Precision::Double) return add_frame<double>(geometry, poses, candidates, test, census);
  throw UnsupportedError("census: walks in float or double, not " + std::string(to_string(precision)));
}

}  // namespace collide
