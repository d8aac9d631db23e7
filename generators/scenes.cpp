#include "scenes.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "collide/error.hpp"
#include "collide/random.hpp"
#include "meshes.hpp"

namespace collide {
namespace {

SceneDescription with_sphere_mesh(std::size_t triangles, double radius, bool analytic = false) {
  SceneDescription scene;
  scene.mesh_specs.push_back(sphere_spec(triangles, radius, analytic));
  scene.meshes.push_back(make_uv_sphere(triangles, radius));
  return scene;
}

// Streams of the scene generators' random numbers, apart from the motion's (object ids).
constexpr uint64_t kPlacementStream = 1ULL << 40;
constexpr uint64_t kRotationStream = 2ULL << 40;
constexpr uint64_t kSpinStream = 3ULL << 40;

}  // namespace

Mat3<double> random_rotation(uint64_t seed, uint64_t stream) {
  // A normalized Gaussian quaternion.
  Eigen::Quaterniond q(normal(seed, stream, 0), normal(seed, stream, 2), normal(seed, stream, 4),
                       normal(seed, stream, 6));
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  Mat3<double> m;
  for (int k = 0; k < 3; ++k) m.row[k] = {r(k, 0), r(k, 1), r(k, 2)};
  return m;
}

SceneDescription make_two_spheres(std::size_t triangles, std::size_t frames, ResponseModel response) {
  SceneDescription scene = with_sphere_mesh(triangles, 1.0);
  scene.frames = frames;
  scene.response = response;
  // 11.1 apart at 0.2 a frame: poles 2 apart (touching) at frame 45.5, so frame 46 overlaps by 0.1.
  ObjectState below, above;
  below.position = {0, -5.55, 0};
  below.velocity = {0, 0.1, 0};
  above.position = {0, 5.55, 0};
  above.velocity = {0, -0.1, 0};
  scene.objects = {below, above};
  return scene;
}

SceneDescription make_sphere_pairs(std::size_t pairs, std::size_t triangles, std::size_t frames, uint64_t seed,
                                   ResponseModel response) {
  if (pairs == 0) throw InputError("sphere-pairs: the pair count must be positive");
  SceneDescription scene = with_sphere_mesh(triangles, 1.0);
  scene.frames = frames;
  scene.seed = seed;
  scene.response = response;
  // Cells far enough apart that spheres bouncing back for the rest of the run never reach a neighbour.
  const double spacing = 40;
  const auto side = std::size_t(std::ceil(std::cbrt(double(pairs)) - 1e-9));
  for (std::size_t k = 0; k < pairs; ++k) {
    const Vec3<double> center{spacing * double(k % side), spacing * double((k / side) % side),
                              spacing * double(k / (side * side))};
    const double gap = 5 + 4 * uniform(seed, kPlacementStream + k, 0);  // surfaces meet after gap / 0.2 frames
    ObjectState left, right;
    left.position = center - Vec3<double>{1 + gap / 2, 0, 0};
    left.velocity = {0.1, 0, 0};
    right.position = center + Vec3<double>{1 + gap / 2, 0, 0};
    right.velocity = {-0.1, 0, 0};
    scene.objects.push_back(left);
    scene.objects.push_back(right);
  }
  return scene;
}

SceneDescription make_brownian(const BrownianOptions& o) {
  if (o.objects == 0) throw InputError("brownian: the object count must be positive");
  if (!(o.density > 0 && o.density < 1)) throw InputError("brownian: the density must be in (0, 1)");
  SceneDescription scene;
  if (o.mesh_spec) {
    nlohmann::json spec = *o.mesh_spec;
    if (o.analytic_spheres) {
      if (auto g = spec.find("generator"); g == spec.end() || *g != "sphere")
        throw InputError("brownian: analytic spheres need the sphere mesh, not " + spec.dump());
      spec["shape"] = "sphere";
    }
    scene.mesh_specs.push_back(spec);
    scene.meshes.push_back(mesh_from_spec(spec, "brownian mesh", ""));
  } else {
    scene = with_sphere_mesh(o.triangles, 1.0, o.analytic_spheres);
  }
  // Unit bounding radius, so that the density means the same for every mesh.
  const double unit_scale = 1.0 / std::max(bounding_sphere(scene.meshes[0]).radius, 1e-300);
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = o.response;
  scene.motion = MotionModel::Brownian;
  const bool fast = o.speed == Speed::Fast;
  scene.brownian_sigma = fast ? 0.5 : 0.02;
  const double side = std::cbrt(double(o.objects) * (4.0 / 3.0) * std::numbers::pi / o.density);
  scene.walls = Aabb{{0, 0, 0}, {side, side, side}};
  const double spin = fast ? 0.2 : 0.02;
  scene.objects.resize(o.objects);
  for (std::size_t i = 0; i < o.objects; ++i) {
    ObjectState& s = scene.objects[i];
    for (int k = 0; k < 3; ++k) s.position[k] = side * uniform(o.seed, kPlacementStream + i, k);
    s.rotation = random_rotation(o.seed, kRotationStream + i);
    s.scale = unit_scale;
    for (int k = 0; k < 3; ++k) s.angular_velocity[k] = spin * normal(o.seed, kSpinStream + i, 2 * k);
  }
  return scene;
}

}  // namespace collide
