#include "collide/precision_choice.hpp"

#include <cfloat>
#include <cmath>
#include <cstdio>

#include "collide/error_bound.hpp"

namespace collide {
namespace {

// The smallest singular value of the linear part is at least 1 / (sqrt(3) |L^-1|_inf): a lower
// bound on how much a pose can shrink an edge, exact enough to size a tolerance.
double least_stretch(const Pose& pose) {
  if (pose.similarity) return pose.scale;
  return 1.0 / (std::sqrt(3.0) * norm_inf(inverse(pose.affine.linear)));
}

struct MeshSizes {
  double radius = 0;  // largest absolute coordinate
  double shortest_edge = std::numeric_limits<double>::infinity();
};

std::vector<MeshSizes> sizes_of(const std::vector<Mesh>& meshes) {
  std::vector<MeshSizes> sizes;
  for (const Mesh& mesh : meshes) {
    MeshSizes s;
    for (const auto& t : mesh)
      for (int k = 0; k < 3; ++k) {
        s.radius = std::fmax(s.radius, max_abs(t.v[k]));
        const Vec3<double> e = t.v[(k + 1) % 3] - t.v[k];
        const double length = std::sqrt(dot(e, e));
        if (length > 0) s.shortest_edge = std::fmin(s.shortest_edge, length);
      }
    sizes.push_back(s);
  }
  return sizes;
}

void widen(SceneExtent& extent, const MeshSizes& mesh, double stretch, double least) {
  extent.object_radius = std::fmax(extent.object_radius, std::sqrt(3.0) * stretch * mesh.radius);
  extent.smallest_feature = std::fmin(extent.smallest_feature, least * mesh.shortest_edge);
}

double unit_roundoff(Precision p) { return p == Precision::Float ? FLT_EPSILON / 2 : DBL_EPSILON / 2; }

double gamma_in(double u, int n) { return n * u / (1 - n * u); }

}  // namespace

SceneExtent extent_of(const Replay& replay) {
  SceneExtent extent;
  const std::vector<MeshSizes> sizes = sizes_of(replay.geometry.meshes);
  const std::size_t n = replay.geometry.object_count();
  for (std::size_t k = 0; k < replay.poses.size(); ++k) {
    const Pose& pose = replay.poses[k];
    extent.offset = std::fmax(extent.offset, norm_inf(pose.affine.translation));
    widen(extent, sizes[replay.geometry.object_mesh[k % n]], pose.stretch, least_stretch(pose));
  }
  return extent;
}

SceneExtent extent_of(const SceneDescription& scene) {
  SceneExtent extent;
  const std::vector<MeshSizes> sizes = sizes_of(scene.meshes);
  const double duration = scene.dt * double(scene.frames);
  for (const ObjectState& o : scene.objects) {
    double reach = norm_inf(o.position);
    if (o.fixed) {  // it never moves, walls or not
      extent.offset = std::fmax(extent.offset, reach);
      widen(extent, sizes[o.mesh], o.scale, o.scale);
      continue;
    }
    reach += norm_inf(o.velocity) * duration + 0.5 * norm_inf(scene.gravity) * duration * duration +
             (scene.motion == MotionModel::Brownian ? 6 * scene.brownian_sigma * std::sqrt(duration) : 0.0);
    if (scene.walls)
      reach = std::fmin(reach, std::fmax(norm_inf(scene.walls->lo), norm_inf(scene.walls->hi)) +
                                   std::sqrt(3.0) * o.scale * sizes[o.mesh].radius);
    extent.offset = std::fmax(extent.offset, reach);
    widen(extent, sizes[o.mesh], o.scale, o.scale);
  }
  return extent;
}

double decision_error_bound(Precision precision, const SceneExtent& extent) {
  const double ud = DBL_EPSILON / 2, u = unit_roundoff(precision);
  const double r = extent.object_radius, t = extent.offset;
  // Coordinates in the first object's frame: its own, and the other's, whose box overlaps it.
  const double magnitude = 4 * r;
  // Poses (double): world rounding and the relative pose, as in conservative_slack for
  // similarities (condition number 1).
  const double poses = gamma_in(ud, 4) * (2 * r + 2 * t) + gamma_in(ud, 16) * 2 * (r + 2 * t);
  // In the narrow phase's precision: the meshes and the relative pose rounded to it, the pose
  // applied, the SAT's shift and dot products.
  const double own = gamma_in(u, 1) * 2 * magnitude + gamma_in(u, 4) * magnitude +
                     (gamma_in(u, 1) + gamma_in(u, 3)) * 2 * magnitude;
  return 2 * (2 * poses + 2 * own);
}

PrecisionChoice choose_precision(const SceneExtent& extent, double tolerance, bool has_filtered) {
  const double allowed = tolerance * extent.smallest_feature;
  const double float_bound = decision_error_bound(Precision::Float, extent);
  const double double_bound = decision_error_bound(Precision::Double, extent);
  char numbers[320];
  std::snprintf(numbers, sizeof numbers,
                "error bounds float %.3g, double %.3g against a tolerance of %.3g (%.3g of the smallest feature "
                "%.3g; objects up to %.3g, origins up to %.3g from the world origin)",
                float_bound, double_bound, allowed, tolerance, extent.smallest_feature, extent.object_radius,
                extent.offset);
  // Only zero-length edges: no feature to scale the tolerance by, so nothing but exact answers is safe.
  if (!std::isfinite(extent.smallest_feature))
    return {has_filtered ? Precision::Filtered : Precision::Double,
            std::string(has_filtered ? "filtered (exact answers)" : "double (this narrow phase has no filtered mode)") +
                ": every triangle edge has zero length, so no tolerance can be scaled to the scene"};
  if (float_bound <= allowed) return {Precision::Float, "float: " + std::string(numbers)};
  if (double_bound <= allowed)
    return {Precision::Double, "double: float's bound exceeds the tolerance; " + std::string(numbers)};
  if (has_filtered)
    return {Precision::Filtered, "filtered (exact answers): both bounds exceed the tolerance; " + std::string(numbers)};
  return {Precision::Double,
          "double, though its bound exceeds the tolerance too (this narrow phase has no filtered "
          "mode; every narrow phase of collide-lab's own has): " +
              std::string(numbers)};
}

}  // namespace collide
