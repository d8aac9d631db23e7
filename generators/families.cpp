#include "families.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <numbers>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "meshes.hpp"
#include "strategies/parallel.hpp"
#include "strategies/registry.hpp"

namespace collide {
namespace {

using std::numbers::pi;

// Streams of the families' random numbers, apart from the motion's (object ids) and from each other.
constexpr uint64_t kPlacementStream = 1ULL << 40;
constexpr uint64_t kRotationStream = 2ULL << 40;
constexpr uint64_t kSpinStream = 3ULL << 40;
constexpr uint64_t kShapeStream = 4ULL << 40;
constexpr uint64_t kClusterStream = 5ULL << 40;

constexpr double kSlowStep = 0.02, kFastStep = 0.5;  // Brownian steps a frame, in radii (as brownian's)
constexpr double kSlowSpin = 0.02, kFastSpin = 0.2;

double sphere_volume(double r) { return 4.0 / 3.0 * pi * r * r * r; }

void require(bool ok, const std::string& what) {
  if (!ok) throw InputError(what);
}

void require_common(const char* family, std::size_t objects, std::size_t triangles, std::size_t frames) {
  require(objects > 0, std::string(family) + ": the object count (--objects) must be positive");
  require(triangles > 0, std::string(family) + ": the triangle count (--triangles) must be positive");
  require(frames > 0, std::string(family) + ": the frame count (--frames) must be positive");
}

void require_density(const char* family, const char* flag, double density) {
  require(density > 0 && density < 1,
          std::string(family) + ": the density (" + flag + ") must be in (0, 1), got " + std::to_string(density));
}

// The scene's first mesh: the given spec, or a sphere of about `triangles` triangles; returns the
// scale that gives it a bounding radius of 1.
double add_small_mesh(SceneDescription& scene, const std::optional<nlohmann::json>& spec, std::size_t triangles,
                      const char* family) {
  const nlohmann::json s = spec ? *spec : sphere_spec(triangles, 1.0);
  scene.mesh_specs.push_back(s);
  scene.meshes.push_back(mesh_from_spec(s, std::string(family) + " mesh", ""));
  return 1.0 / std::max(bounding_sphere(scene.meshes.back()).radius, 1e-300);
}

void set_motion(SceneDescription& scene, Speed speed, bool brownian_when_slow) {
  if (speed == Speed::Fast || brownian_when_slow) {
    scene.motion = MotionModel::Brownian;
    scene.brownian_sigma = speed == Speed::Fast ? kFastStep : kSlowStep;
  }
}

void set_spin(ObjectState& o, uint64_t seed, std::size_t i, double spin) {
  for (int k = 0; k < 3; ++k) o.angular_velocity[k] = spin * normal(seed, kSpinStream + i, 2 * k);
}

Mat3<double> about_x(double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {{{1, 0, 0}, {0, c, -s}, {0, s, c}}};
}

// Whether two placed meshes touch, as the OBB tree decides it in double: the families place
// objects at a known gap or depth by bisecting on it.
class ContactProbe {
 public:
  ContactProbe(std::vector<Mesh> meshes, uint32_t mesh_a, uint32_t mesh_b) {
    geometry_.meshes = std::move(meshes);
    geometry_.object_mesh = {mesh_a, mesh_b};
    // One pair a call: on one thread, so that probes may run side by side, each on its own.
    StrategyOptions one_thread;
    one_thread.values[threads_option().name] = "1";
    narrow_ = find_narrow("obb-tree").make(one_thread);
    narrow_->prepare(geometry_);
  }
  bool touch(const Pose& a, const Pose& b) {
    const Pose poses[2] = {a, b};
    const Pair candidate{0, 1};
    narrow_->collide(std::span<const Pose>(poses, 2), std::span<const Pair>(&candidate, 1), hits_);
    return !hits_.empty();
  }

 private:
  SceneGeometry geometry_;
  std::unique_ptr<NarrowPhase> narrow_;
  std::vector<Pair> hits_;
};

struct Touching {
  double touching, apart;  ///< offsets at which the pair touches and does not, within the tolerance
};

// The first offset at which `touches` holds, coming down from `far` (apart) in steps toward
// `stop`, bisected to `tolerance`; nothing where none of the steps touches.
std::optional<Touching> first_touch_below(const std::function<bool(double)>& touches, double far, double stop,
                                          double step, double tolerance) {
  if (touches(far)) return std::nullopt;
  for (double apart = far; apart > stop; apart -= step) {
    double touching = std::max(stop, apart - step);
    if (!touches(touching)) continue;
    while (apart - touching > tolerance) {
      const double mid = 0.5 * (touching + apart);
      (touches(mid) ? touching : apart) = mid;
    }
    return Touching{touching, apart};
  }
  return std::nullopt;
}

// Offsets are found to a millionth of a radius: far below any gap or depth a family asks for.
constexpr double kTolerance = 1e-6;

// Fewer make each torus 3 segments around (make_torus), a triangular ring whose hole is too small
// for the other ring to pass through without touching: linked, the pair would never be apart.
constexpr std::size_t kLeastLinkedTorusTriangles = 21;

}  // namespace

SceneDescription make_mixed_sizes(const MixedSizesOptions& o) {
  require_common("mixed-sizes", o.objects, o.triangles, o.frames);
  require_density("mixed-sizes", "--density", o.density);
  require(o.min_size > 0 && o.min_size <= o.max_size && std::isfinite(o.max_size),
          "mixed-sizes: the sizes (--min-size, --max-size) must be positive, the least at most the largest");
  SceneDescription scene;
  scene.mesh_specs = {
      sphere_spec(o.triangles, 1.0),
      {{"generator", "cube"}, {"half_side", 1.0 / std::sqrt(3.0)}},
      {{"generator", "torus"}, {"triangles", o.triangles}, {"major_radius", 0.75}, {"minor_radius", 0.25}}};
  std::vector<double> radius;  // each mesh's bounding radius, about 1
  for (const auto& spec : scene.mesh_specs) {
    scene.meshes.push_back(mesh_from_spec(spec, "mixed-sizes mesh", ""));
    radius.push_back(bounding_sphere(scene.meshes.back()).radius);
  }
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = o.response;
  set_motion(scene, o.speed, true);
  const double spin = o.speed == Speed::Fast ? kFastSpin : kSlowSpin;
  const double log_min = std::log(o.min_size), log_span = std::log(o.max_size) - log_min;
  scene.objects.resize(o.objects);
  double volume = 0;
  for (std::size_t i = 0; i < o.objects; ++i) {
    ObjectState& s = scene.objects[i];
    s.mesh = uint32_t(random_bits(o.seed, kShapeStream + i, 0) % scene.meshes.size());
    // uniform() is in (0, 1]: 1 - u reaches the least size as well.
    const double size = std::exp(log_min + log_span * (1 - uniform(o.seed, kShapeStream + i, 1)));
    s.scale = size / radius[s.mesh];
    volume += sphere_volume(s.scale * radius[s.mesh]);
    s.rotation = random_rotation(o.seed, kRotationStream + i);
    set_spin(s, o.seed, i, spin);
  }
  const double side = std::cbrt(volume / o.density);
  scene.walls = Aabb{{0, 0, 0}, {side, side, side}};
  for (std::size_t i = 0; i < o.objects; ++i)
    for (int k = 0; k < 3; ++k) scene.objects[i].position[k] = side * uniform(o.seed, kPlacementStream + i, k);
  return scene;
}

SceneDescription make_ground(const GroundOptions& o) {
  require_common("ground", o.objects, o.triangles, o.frames);
  require_density("ground", "--density", o.density);
  require(o.terrain_triangles >= 2 && o.terrain_triangles <= kMostSpecTriangles,
          "ground: the terrain's triangles (--terrain-triangles) must be 2 to 10^8, got " +
              std::to_string(o.terrain_triangles));
  require(o.relief >= 0 && o.relief <= 1, "ground: the relief (--relief) must be in [0, 1] of the world's side");
  require(o.resting >= 0 && o.resting <= 1, "ground: the resting fraction (--resting) must be in [0, 1]");
  require(o.gap >= 0 && o.gap <= 1, "ground: the resting gap (--gap) must be in [0, 1] radii");
  SceneDescription scene;
  const double unit_scale = add_small_mesh(scene, o.mesh_spec, o.triangles, "ground");
  const double side = std::cbrt(double(o.objects) * sphere_volume(1.0) / o.density);
  const nlohmann::json terrain = terrain_spec(o.terrain_triangles, side, side, o.relief * side, o.bumps, o.seed);
  const HeightField field = height_field_from_spec(terrain, "ground terrain");
  scene.mesh_specs.push_back(terrain);
  scene.meshes.push_back(make_terrain(field));
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = o.response;
  set_motion(scene, o.speed, true);
  scene.walls = Aabb{{0, 0, 0}, {side, side, side}};
  const double spin = o.speed == Speed::Fast ? kFastSpin : kSlowSpin;
  const MeshSphere small = bounding_sphere(scene.meshes[0]);
  const double lift = unit_scale * std::sqrt(dot(small.center, small.center)) + 1;  // origin to the sphere's far side
  const auto resting = std::size_t(std::llround(o.resting * double(o.objects)));
  // Each object from its own seed streams: placed on every core, the same scene as on one. A
  // resting object takes tens of contact tests on its way down: a million of them are worth every
  // core.
  const int threads = resting >= 1024 ? hardware_threads() : 1;
  std::vector<std::unique_ptr<ContactProbe>> probes(static_cast<std::size_t>(threads));
  const Pose terrain_pose = make_similarity_pose(Mat3<double>::identity(), 1.0, {0, 0, 0});
  scene.objects.resize(o.objects);
  parallel::for_parts(
      o.objects, parallel::uneven_parts(o.objects, threads), threads, true, [&](std::size_t begin, std::size_t end) {
        std::unique_ptr<ContactProbe>& probe = probes[std::size_t(parallel::thread_index())];
        for (std::size_t i = begin; i < end; ++i) {
          ObjectState& s = scene.objects[i];
          s.scale = unit_scale;
          s.rotation = random_rotation(o.seed, kRotationStream + i);
          set_spin(s, o.seed, i, spin);
          s.position.x = side * uniform(o.seed, kPlacementStream + i, 0);
          s.position.z = side * uniform(o.seed, kPlacementStream + i, 2);
          // With its origin this high, the object's bounding sphere clears every point of the terrain.
          const double clear = field.highest_near(s.position.x, s.position.z, lift) + lift;
          if (i >= resting) {
            s.position.y = std::max(clear + o.gap, clear + (side - clear) * uniform(o.seed, kPlacementStream + i, 1));
            continue;
          }
          if (!probe) probe = std::make_unique<ContactProbe>(scene.meshes, 0, 1);
          // Resting: lowered from clear of the terrain to where its mesh first touches it, then raised by the gap.
          auto at = [&](double y) {
            return make_similarity_pose(s.rotation, s.scale, {s.position.x, y, s.position.z});
          };
          const auto touch = first_touch_below([&](double y) { return probe->touch(at(y), terrain_pose); }, clear,
                                               -lift, 0.05, kTolerance);
          // Touching: a tolerance deeper than the first contact found, so that every narrow phase agrees.
          s.position.y = !touch ? clear + o.gap : o.gap > 0 ? touch->apart + o.gap : touch->touching - kTolerance;
          s.fixed = o.resting_fixed;
        }
      });
  ObjectState ground;
  ground.mesh = 1;
  ground.fixed = true;
  scene.objects.push_back(ground);
  return scene;
}

SceneDescription make_pile(const PileOptions& o) {
  require_common("pile", o.objects, o.triangles, o.frames);
  require(o.gravity >= 0 && std::isfinite(o.gravity), "pile: the gravity (--gravity) must not be negative");
  require(o.overlap >= 0 && o.overlap < 0.5, "pile: the overlap (--overlap) must be in [0, 0.5) radii");
  SceneDescription scene;
  const double unit_scale = add_small_mesh(scene, o.mesh_spec, o.triangles, "pile");
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = ResponseModel::Elastic;
  scene.gravity = {0, -o.gravity, 0};
  set_motion(scene, o.speed, false);
  const MeshSphere small = bounding_sphere(scene.meshes[0]);
  const double reach = unit_scale * std::sqrt(dot(small.center, small.center)) + 1;
  // Every object in the same seeded orientation: one touching distance along each axis holds for
  // every pair of neighbours.
  const Mat3<double> turn = random_rotation(o.seed, kRotationStream);
  std::vector<double> spacing(3);
  {
    ContactProbe probe(scene.meshes, 0, 0);
    const Pose origin = make_similarity_pose(turn, unit_scale, {0, 0, 0});
    for (int k = 0; k < 3; ++k) {
      auto touches = [&](double s) {
        Vec3<double> at{0, 0, 0};
        at[k] = s;
        return probe.touch(origin, make_similarity_pose(turn, unit_scale, at));
      };
      const auto touch = first_touch_below(touches, 2 * reach + 1e-6, 0.0, 0.02, kTolerance);
      if (!touch) throw InputError("pile: two copies of the mesh side by side never touch; pick another mesh");
      spacing[k] = std::max(touch->touching - o.overlap, 0.5 * touch->touching);
    }
  }
  // One tile under each column, a tenth of the spacing apart so that tiles never touch each other.
  const double tile = 0.45 * std::min(spacing[0], spacing[2]);
  scene.mesh_specs.push_back({{"generator", "cube"}, {"half_side", tile}});
  scene.meshes.push_back(make_cube(tile));
  double base = 0;  // the bottom layer's height: touching the tiles, as deep as neighbours overlap
  {
    ContactProbe probe(scene.meshes, 0, 1);
    const Pose tile_pose = make_similarity_pose(Mat3<double>::identity(), 1.0, {0, -tile, 0});
    auto touches = [&](double y) { return probe.touch(make_similarity_pose(turn, unit_scale, {0, y, 0}), tile_pose); };
    const auto touch = first_touch_below(touches, reach + 1e-6, -reach, 0.02, kTolerance);
    if (!touch) throw InputError("pile: the mesh never touches the floor below it; pick another mesh");
    base = touch->touching - o.overlap;
  }
  const std::size_t layers =
      o.layers ? o.layers : std::max<std::size_t>(1, std::size_t(std::llround(std::cbrt(double(o.objects)))));
  const auto columns = std::size_t(std::ceil(std::sqrt(std::ceil(double(o.objects) / double(layers))) - 1e-9));
  const std::size_t per_layer = columns * columns;
  const std::size_t used_layers = (o.objects + per_layer - 1) / per_layer;
  const double spin = o.speed == Speed::Fast ? kFastSpin : 0.0;
  for (std::size_t i = 0; i < o.objects; ++i) {
    ObjectState s;
    s.scale = unit_scale;
    s.rotation = turn;
    const std::size_t layer = i / per_layer, column = i % per_layer;
    s.position = {(double(column % columns) + 0.5) * spacing[0], base + double(layer) * spacing[1],
                  (double(column / columns) + 0.5) * spacing[2]};
    if (spin) set_spin(s, o.seed, i, spin);
    scene.objects.push_back(s);
  }
  for (std::size_t c = 0; c < std::min(per_layer, o.objects); ++c) {
    ObjectState floor;
    floor.mesh = 1;
    floor.fixed = true;
    floor.position = {(double(c % columns) + 0.5) * spacing[0], -tile, (double(c / columns) + 0.5) * spacing[2]};
    scene.objects.push_back(floor);
  }
  const double top = base + double(used_layers) * spacing[1] + 4 * reach;
  scene.walls = Aabb{{0, 0, 0}, {double(columns) * spacing[0], top, double(columns) * spacing[2]}};
  return scene;
}

SceneDescription make_clusters(const ClustersOptions& o) {
  require_common("clusters", o.objects, o.triangles, o.frames);
  require_density("clusters", "--density", o.density);
  require_density("clusters", "--cluster-density", o.cluster_density);
  require(o.clusters > 0 && o.clusters <= o.objects,
          "clusters: the cluster count (--clusters) must be from 1 to the object count");
  require(o.density < o.cluster_density, "clusters: the density (--density) must be below --cluster-density");
  SceneDescription scene;
  const double unit_scale = add_small_mesh(scene, o.mesh_spec, o.triangles, "clusters");
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = o.response;
  set_motion(scene, o.speed, true);
  const double side = std::cbrt(double(o.objects) * sphere_volume(1.0) / o.density);
  scene.walls = Aabb{{0, 0, 0}, {side, side, side}};
  const double spin = o.speed == Speed::Fast ? kFastSpin : kSlowSpin;
  scene.objects.resize(o.objects);
  std::size_t first = 0;
  for (std::size_t c = 0; c < o.clusters; ++c) {
    // An equal share each, the first clusters taking the remainder.
    const std::size_t count = o.objects / o.clusters + (c < o.objects % o.clusters ? 1 : 0);
    const double ball = std::cbrt(double(count) / o.cluster_density);  // count unit spheres at that fraction
    require(2 * ball < side,
            "clusters: a cluster's ball does not fit in the world; raise --cluster-density or "
            "lower --density");
    Vec3<double> centre;
    for (int k = 0; k < 3; ++k) centre[k] = ball + (side - 2 * ball) * uniform(o.seed, kClusterStream + c, k);
    for (std::size_t i = first; i < first + count; ++i) {
      ObjectState& s = scene.objects[i];
      Vec3<double> d{normal(o.seed, kPlacementStream + i, 0), normal(o.seed, kPlacementStream + i, 2),
                     normal(o.seed, kPlacementStream + i, 4)};
      const double length = std::sqrt(dot(d, d));
      // Uniform in the ball: the radius as the cube root of a uniform.
      const double r = ball * std::cbrt(uniform(o.seed, kPlacementStream + i, 6));
      s.position = length > 0 ? centre + (r / length) * d : centre;
      s.rotation = random_rotation(o.seed, kRotationStream + i);
      s.scale = unit_scale;
      set_spin(s, o.seed, i, spin);
    }
    first += count;
  }
  return scene;
}

SceneDescription make_big_meshes(const BigMeshesOptions& o) {
  require_common("big-meshes", o.objects, o.triangles, o.frames);
  require(o.gap > 0 && o.gap < 1, "big-meshes: the gap (--gap) must be in (0, 1) bounding radii");
  require(o.mesh_spec || o.shape != BigShape::Torus || o.triangles >= kLeastLinkedTorusTriangles,
          "big-meshes: linked tori need at least " + std::to_string(kLeastLinkedTorusTriangles) +
              " triangles each (--triangles), got " + std::to_string(o.triangles) +
              "; fewer cannot link without touching");
  SceneDescription scene;
  scene.frames = o.frames;
  scene.seed = o.seed;
  scene.response = o.response;
  set_motion(scene, o.speed, false);
  // The pair's meshes (the second of a pair instancing mesh b), and where its second object sits
  // when the pair is surely apart, in the first's frame, along x.
  uint32_t b = 0;
  Mat3<double> turn = random_rotation(o.seed, kRotationStream);
  if (o.mesh_spec) {
    scene.mesh_specs = {*o.mesh_spec};
  } else if (o.shape == BigShape::Torus) {
    scene.mesh_specs = {
        {{"generator", "torus"}, {"triangles", o.triangles}, {"major_radius", 1.0}, {"minor_radius", 0.25}}};
    turn = about_x(pi / 2);  // the second ring upright, through the first's hole
  } else if (o.shape == BigShape::Blob) {
    for (uint64_t k = 0; k < 2; ++k)
      scene.mesh_specs.push_back({{"generator", "blob"},
                                  {"triangles", o.triangles},
                                  {"radius", 1.0},
                                  {"roughness", 0.4},
                                  {"seed", o.seed + k}});
    b = 1;
  } else {
    scene.mesh_specs = {sphere_spec(o.triangles, 1.0)};
  }
  for (const auto& spec : scene.mesh_specs) scene.meshes.push_back(mesh_from_spec(spec, "big-meshes mesh", ""));
  const MeshSphere sa = bounding_sphere(scene.meshes[0]), sb = bounding_sphere(scene.meshes[b]);
  // Both scaled to a bounding radius of 1, so that the gap is in those radii.
  const double scale_a = 1.0 / std::max(sa.radius, 1e-300), scale_b = 1.0 / std::max(sb.radius, 1e-300);
  double far = scale_a * std::sqrt(dot(sa.center, sa.center)) + scale_b * std::sqrt(dot(sb.center, sb.center)) + 2 +
               1e-6;  // the bounding spheres apart
  if (!o.mesh_spec && o.shape == BigShape::Torus)
    far = scale_a * 1.0;  // linked rings centred a major radius apart: each tube through the other's hole, apart
  double offset = 0;
  if (o.objects >= 2) {
    ContactProbe probe(scene.meshes, 0, b);
    const Pose first = make_similarity_pose(Mat3<double>::identity(), scale_a, {0, 0, 0});
    auto touches = [&](double s) { return probe.touch(first, make_similarity_pose(turn, scale_b, {s, 0, 0})); };
    const auto touch = first_touch_below(touches, far, 0.0, 0.01 * far, kTolerance);
    if (!touch) throw InputError("big-meshes: the two meshes never touch when brought together; pick another mesh");
    offset = touch->apart + o.gap;
  }
  // The second approaches at 2 gap over the run: apart in the first half, touching in the second.
  const double approach = o.frames > 1 ? 2 * o.gap / (double(o.frames - 1) * scene.dt) : 0.0;
  const double spin = o.speed == Speed::Fast ? kFastSpin : 0.0;
  const double spacing = offset + 6;  // a lattice cell wider than a pair
  const std::size_t pairs = (o.objects + 1) / 2;
  const auto side = std::size_t(std::ceil(std::cbrt(double(pairs)) - 1e-9));
  for (std::size_t k = 0; k < pairs; ++k) {
    const Vec3<double> centre{spacing * double(k % side), spacing * double((k / side) % side),
                              spacing * double(k / (side * side))};
    // The whole pair turned about its first object: the same gap in every orientation.
    const Mat3<double> q = random_rotation(o.seed, kRotationStream + 1 + k);
    ObjectState a;
    a.mesh = 0;
    a.scale = scale_a;
    a.position = centre;
    a.rotation = q;
    scene.objects.push_back(a);
    if (scene.objects.size() == o.objects) break;
    ObjectState second;
    second.mesh = b;
    second.scale = scale_b;
    const Vec3<double> along = q * Vec3<double>{1, 0, 0};
    second.position = centre + offset * along;
    second.rotation = q * turn;
    second.velocity = -approach * along;
    scene.objects.push_back(second);
  }
  for (std::size_t i = 0; i < scene.objects.size(); ++i)
    if (spin) set_spin(scene.objects[i], o.seed, i, spin);
  return scene;
}

}  // namespace collide
