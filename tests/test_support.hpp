#pragma once
// Shared by the tests: seeded random scenes and run helpers. Seeds come from the clock unless
// COLLIDE_TEST_SEED is set, and every test prints its seed so a failure can be replayed.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/scene_description.hpp"
#include "generators/meshes.hpp"
#include "pipeline/simulation.hpp"
#include "strategies/registry.hpp"

namespace collide::test {

inline uint64_t test_seed() {
  if (const char* s = std::getenv("COLLIDE_TEST_SEED")) return std::strtoull(s, nullptr, 10);
  return uint64_t(std::chrono::steady_clock::now().time_since_epoch().count());
}

/// Under compute-sanitizer (scripts/gpu-host validate sets COLLIDE_SANITIZING) every kernel runs tens of times
/// slower: the GPU tests keep their scenes and code paths but replay fewer frames.
inline bool sanitizing() { return std::getenv("COLLIDE_SANITIZING") != nullptr; }
/// Whether this build has the GPU strategies (built with CUDA), whether or not a GPU is here.
inline bool gpu_strategies_built() {
  for (const auto& s : broad_strategies())
    if (s.name == "gpu-cell-sweep") return true;
  return false;
}
inline std::size_t test_frames(std::size_t frames) { return sanitizing() ? std::min<std::size_t>(frames, 2) : frames; }

#define COLLIDE_SEED_TRACE(seed) SCOPED_TRACE("replay with COLLIDE_TEST_SEED=" + std::to_string(seed))

/// Strategies that can run here: GPU ones only with a CUDA device (their own tests report skipped).
template <class Strategy>
bool runs_here(const Strategy& s) {
  return device_available(s.device);
}

inline PipelineConfig config(const std::string& broad, const std::string& narrow, Precision p = Precision::Double,
                             TriTest t = TriTest::Sat, BoundsKind b = BoundsKind::Cube) {
  PipelineConfig c;
  c.broad = broad;
  c.narrow = narrow;
  c.options = {p, t, b};
  return c;
}

inline PipelineConfig reference_config(Precision p = Precision::Double) {
  return config(kReferenceBroad, kReferenceNarrow, p);
}

/// A mixed scene: spheres, cubes, tori and blobs of different sizes, random orientations, uniform
/// scales and velocities, in a box sized so that about `crowding` boxes overlap each object.
inline SceneDescription random_scene(uint64_t seed, std::size_t objects, std::size_t frames, double crowding = 1.0) {
  SceneDescription scene;
  scene.seed = seed;
  scene.frames = test_frames(frames);
  scene.mesh_specs = {sphere_spec(60, 1.0),
                      {{"generator", "cube"}, {"half_side", 0.8}},
                      {{"generator", "torus"}, {"triangles", 120}, {"major_radius", 1.0}, {"minor_radius", 0.35}},
                      {{"generator", "blob"}, {"triangles", 100}, {"radius", 1.0}, {"seed", seed % 1000}}};
  for (const auto& spec : scene.mesh_specs) scene.meshes.push_back(mesh_from_spec(spec, "test", ""));
  const double side = 2.2 * std::cbrt(double(objects) / crowding);
  for (std::size_t i = 0; i < objects; ++i) {
    ObjectState o;
    o.mesh = uint32_t(random_bits(seed, i, 0) % scene.meshes.size());
    for (int k = 0; k < 3; ++k) {
      o.position[k] = side * uniform(seed, i, 1 + k);
      o.velocity[k] = 0.15 * normal(seed, i, 10 + 2 * k);
      o.angular_velocity[k] = 0.1 * normal(seed, i, 20 + 2 * k);
    }
    o.scale = 0.6 + 0.8 * uniform(seed, i, 30);
    const double angle = 6.283185307179586 * uniform(seed, i, 31);
    o.rotation = {{{std::cos(angle), -std::sin(angle), 0}, {std::sin(angle), std::cos(angle), 0}, {0, 0, 1}}};
    scene.objects.push_back(o);
  }
  return scene;
}

/// A run's colliding pairs over all its frames.
inline std::size_t total_pairs(const RunResult& run) {
  std::size_t n = 0;
  for (const auto& frame : run.frames) n += frame.size();
  return n;
}

/// random_scene's crowd with analytic convex polytopes of 24 and 100 faces (a third of the objects
/// on the larger) and analytic boxes among the tori and blobs, of scales from 0.3 to 2.3.
inline SceneDescription polytope_crowd(uint64_t seed, std::size_t objects) {
  SceneDescription scene = random_scene(seed, objects, test_frames(4), 2.5);
  scene.mesh_specs[1]["shape"] = "box";
  scene.mesh_specs[0] = {{"generator", "polytope"}, {"triangles", 24}, {"seed", seed % 100}, {"shape", "convex"}};
  scene.mesh_specs.push_back(
      {{"generator", "polytope"}, {"triangles", 100}, {"seed", 1 + seed % 100}, {"shape", "convex"}});
  scene.meshes[0] = mesh_from_spec(scene.mesh_specs[0], "test", "");
  scene.meshes.push_back(mesh_from_spec(scene.mesh_specs[4], "test", ""));
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    if (i % 3 == 0) scene.objects[i].mesh = 4;
    scene.objects[i].scale = 0.3 + 2.0 * uniform(seed, i, 78);
  }
  return scene;
}

/// The V-Collide demo's folder: the repository's data/ (COLLIDE_DATA overrides it, as for `collide`).
inline std::string vcollide_sample_dir() {
  const char* override_dir = std::getenv("COLLIDE_DATA");
  return std::string(override_dir ? override_dir : COLLIDE_TEST_DATA) + "/vcollide-nbody";
}

/// The sample travels with the repository: a missing one fails the test, it never skips it. The
/// empty branch keeps a caller's `else` from binding to this `if`, as gtest's own macros do.
#define REQUIRE_VCOLLIDE_SAMPLE(dir)               \
  if (std::filesystem::exists((dir) + "/trans")) { \
  } else                                           \
    FAIL() << "V-Collide sample not found at " << (dir) << " (COLLIDE_DATA names the folder that holds vcollide-nbody/)"

/// The sample's 100 frames, or under the sanitizer frames 50 to 59 (four of them with contacts).
inline Replay vcollide_sample_for_gpu_tests(const Replay& full) {
  if (!sanitizing() || full.frame_count() < 60) return full;
  Replay r;
  r.geometry = full.geometry;
  for (std::size_t f = 50; f < 60; ++f) {
    const auto frame = full.frame(f);
    r.poses.insert(r.poses.end(), frame.begin(), frame.end());
  }
  return r;
}

/// Every nth frame of a replay, from the first.
inline Replay every_nth_frame(const Replay& full, std::size_t nth) {
  Replay r;
  r.geometry = full.geometry;
  for (std::size_t f = 0; f < full.frame_count(); f += nth) {
    const auto frame = full.frame(f);
    r.poses.insert(r.poses.end(), frame.begin(), frame.end());
  }
  return r;
}

/// Layouts that strain a broad phase's assumptions, each two frames of cubes: flat, on a line, all
/// at one point, far from the origin, one huge box among small ones, and enough objects for a fine
/// grid; boxes that grow or shrink or leave the first frame's extent in the second (a grid kept
/// from one frame to the next: gpu-cell-sweep's); and a lattice far from the origin whose cube
/// boxes touch to the last bits of a double (sweeps that compare rounded bounds). Named for
/// failure messages.
inline std::vector<std::pair<std::string, Replay>> awkward_layouts(uint64_t seed) {
  std::vector<std::pair<std::string, Replay>> out;
  const auto layout = [&](const std::string& name, std::size_t n, auto&& place) {
    Replay r;
    r.geometry.meshes = {mesh_from_spec({{"generator", "cube"}, {"half_side", 0.5}}, "test", "")};
    r.geometry.object_mesh.assign(n, 0);
    for (std::size_t frame = 0; frame < 2; ++frame)
      for (std::size_t i = 0; i < n; ++i) {
        double scale = 1;
        const Vec3<double> at = place(i, frame, scale);
        r.poses.push_back(make_similarity_pose(Mat3<double>::identity(), scale, at));
      }
    out.emplace_back(name, std::move(r));
  };
  const auto u = [&](std::size_t i, std::size_t frame, int k) { return uniform(seed, i, 100 * frame + k); };
  layout("flat", 400, [&](std::size_t i, std::size_t f, double&) {
    return Vec3<double>{30 * u(i, f, 0), 30 * u(i, f, 1), 0};
  });
  layout("line", 300, [&](std::size_t i, std::size_t f, double&) { return Vec3<double>{100 * u(i, f, 0), 0, 0}; });
  layout("one point", 50, [&](std::size_t, std::size_t, double&) { return Vec3<double>{1, 2, 3}; });
  layout("far away", 300, [&](std::size_t i, std::size_t f, double&) {
    return Vec3<double>{1e9 + 8 * u(i, f, 0), -1e9 + 8 * u(i, f, 1), 1e9 + 8 * u(i, f, 2)};
  });
  layout("one huge box", 500, [&](std::size_t i, std::size_t f, double& scale) {
    if (i == 7) scale = 60;
    return Vec3<double>{40 * u(i, f, 0), 40 * u(i, f, 1), 40 * u(i, f, 2)};
  });
  // Boxes the cell sweeps leave out of their grid (cell_sweep.hpp's large_boxes): a container
  // holding every other box, a few large boxes overlapping each other and the small ones, large
  // boxes that shrink in the second frame (the grid of the first no longer leaves them out), and
  // sizes over three decades (too many large ones to leave out).
  layout("a container", 3000, [&](std::size_t i, std::size_t f, double& scale) {
    if (i == 1234) {
      scale = 100;
      return Vec3<double>{20, 20, 20};
    }
    return Vec3<double>{40 * u(i, f, 0), 40 * u(i, f, 1), 40 * u(i, f, 2)};
  });
  layout("a few large boxes", 3000, [&](std::size_t i, std::size_t f, double& scale) {
    if (i % 300 == 17) scale = 10 + 20 * u(i, f, 3);
    return Vec3<double>{40 * u(i, f, 0), 40 * u(i, f, 1), 40 * u(i, f, 2)};
  });
  layout("large boxes shrinking", 3000, [&](std::size_t i, std::size_t f, double& scale) {
    if (i % 250 == 3 && f == 0) scale = 30;
    return Vec3<double>{40 * u(i, 0, 0), 40 * u(i, 0, 1), 40 * u(i, 0, 2)};
  });
  layout("sizes over decades", 2000, [&](std::size_t i, std::size_t f, double& scale) {
    scale = 0.1 * std::pow(10.0, 3 * u(i, f, 3));
    return Vec3<double>{60 * u(i, f, 0), 60 * u(i, f, 1), 60 * u(i, f, 2)};
  });
  layout("fine grid", 4000, [&](std::size_t i, std::size_t f, double&) {
    return Vec3<double>{40 * u(i, f, 0), 40 * u(i, f, 1), 40 * u(i, f, 2)};
  });
  // A grid of 2,500 cubes has columns little wider than a box (16 x 8 across 40): doubled boxes
  // outgrow them, halved ones fit them with room to spare.
  for (const auto& [name, first, second] :
       {std::tuple{"growing boxes", 1.0, 2.0}, std::tuple{"shrinking boxes", 2.0, 1.0}})
    layout(name, 2500, [&, first, second](std::size_t i, std::size_t f, double& scale) {
      scale = f == 0 ? first : second;
      return Vec3<double>{40 * u(i, 0, 0), 40 * u(i, 0, 1), 40 * u(i, 0, 2)};  // in place
    });
  layout("leaving the extent", 1500, [&](std::size_t i, std::size_t f, double&) {
    const double shift = f == 0 ? 0 : (i % 2 ? 100 : -60);  // past both ends of the first frame's
    return Vec3<double>{40 * u(i, 0, 0) + shift, 40 * u(i, 0, 1) + shift, 40 * u(i, 0, 2) - shift};
  });
  // Lattice neighbours 2 r apart (r: the cube boxes' half side, give or take 1e-13 of it), 1e7
  // from the origin, where a double's step is 2e-9: whether they touch is the rounding's call. In
  // the second frame a sixth of them move 1e-9 (half a step).
  const double r = bounding_sphere(make_cube(0.5)).radius;
  layout("nearly touching far away", 1000, [&, r](std::size_t i, std::size_t f, double&) {
    const double jitter[3] = {0, 1e-13, -1e-13};
    const double step = 2 * r * (1 + jitter[i % 3]) + (f == 1 && i % 6 == 0 ? 1e-9 : 0);
    return Vec3<double>{1e7 + step * double(i % 10), -1e7 + step * double(i / 10 % 10), 1e7 + step * double(i / 100)};
  });
  return out;
}

/// Two unit cubes, the first sheared (x += 1.5 y: it reaches x = 2.5 at its top), the second at
/// (x, 0, 0): they touch for x below 3.5 only.
inline Replay sheared_cube_and_cube(double x) {
  Replay replay;
  replay.geometry.meshes = {make_cube(1.0)};
  replay.geometry.object_mesh = {0, 0};
  const double shear[16] = {1, 1.5, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::string why;
  replay.poses = {*make_pose(shear, why), make_similarity_pose(Mat3<double>::identity(), 1.0, {x, 0, 0})};
  return replay;
}

/// The poses of a scene's run, recorded once so that every strategy replays the same frames.
inline Replay record(const SceneDescription& scene) { return simulate(scene, PipelineConfig{}).replay; }

/// The replay with every object but each third kept at its first frame's pose: poses repeated bit
/// for bit, as --static keeps them.
inline Replay mostly_frozen(const Replay& moving) {
  Replay r = moving;
  const std::size_t n = r.geometry.object_count();
  for (std::size_t f = 1; f < r.frame_count(); ++f)
    for (std::size_t i = 0; i < n; ++i)
      if (i % 3 != 0) r.poses[f * n + i] = moving.poses[i];
  return r;
}

/// A scene of one object of the mesh `mesh` is refused in one line that names the mesh and says
/// `needle`.
inline void expect_scene_mesh_error(const nlohmann::json& mesh, const std::string& needle) {
  const nlohmann::json doc = {{"meshes", {mesh}}, {"objects", {{{"mesh", 0}}}}};
  try {
    parse_scene_json(doc, "bad.json", "", mesh_from_spec);
    ADD_FAILURE() << "accepted " << mesh.dump();
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.json: meshes[0]"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

}  // namespace collide::test
