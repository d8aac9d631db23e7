// narrow `spheres`: analytic spheres against the rule computed independently in integers, and a
// Brownian scene of analytic spheres against the exact oracle on their tessellations.
#include <algorithm>
#include <cmath>
#include <random>

#include "collide/error.hpp"
#include "collide/scene_description.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "strategies/cpu_strategies.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;

// Coordinates are integers of a unit of 2^-30, below 2^53 units: exact doubles, and the rule
// |R1 - R2| <= |D| <= R1 + R2 is decided exactly on their squares in 128-bit integers.
constexpr double kUnit = 0x1p-30;
using I128 = __int128;

struct IntPair {
  int64_t r1, r2;
  int64_t base[3];  // the first centre
  int64_t d[3];     // the second centre minus the first
  bool meet() const {
    const I128 d2 = I128(d[0]) * d[0] + I128(d[1]) * d[1] + I128(d[2]) * d[2];
    const I128 sum = I128(r1) + r2, difference = I128(r1) - r2;
    return difference * difference <= d2 && d2 <= sum * sum;
  }
};

// A Pythagorean quadruple a^2 + b^2 + c^2 = e^2, parameters below `limit`.
void quadruple(std::mt19937_64& rng, int64_t limit, int64_t (&abc)[3], int64_t& e) {
  std::uniform_int_distribution<int64_t> p(0, limit - 1);
  int64_t m, n, s, t;
  do {
    m = p(rng), n = p(rng), s = p(rng), t = p(rng);
  } while (m + n + s + t == 0);
  abc[0] = m * m + n * n - s * s - t * t;
  abc[1] = 2 * (m * t + n * s);
  abc[2] = 2 * (n * t - m * s);
  e = m * m + n * n + s * s + t * t;
}

// Pairs on the edge of the rule: touching outside and inside at representable distances, a unit
// apart or overlapping, one inside the other, concentric, equal, and random. `hard`: magnitudes
// up to 2^52 units, where double may round a unit's gap away; else below 2^23, where it is exact.
std::vector<IntPair> edge_pairs(std::mt19937_64& rng, bool hard, std::size_t count) {
  const int64_t param = hard ? (int64_t(1) << 25) : (int64_t(1) << 10);
  const int64_t big = hard ? (int64_t(1) << 51) : (int64_t(1) << 21);
  std::uniform_int_distribution<int64_t> base(-(int64_t(1) << 50), int64_t(1) << 50), radius(1, big), sign(0, 1);
  std::vector<IntPair> out;
  while (out.size() < count) {
    IntPair p{};
    for (int64_t& b : p.base) b = base(rng);
    int64_t abc[3], e;
    quadruple(rng, param, abc, e);
    const int kind = int(out.size() % 10);
    const int64_t nudge = sign(rng) ? 1 : -1;
    std::uniform_int_distribution<int64_t> split(0, e);
    switch (kind) {
      case 0:  // touching outside: |D| = R1 + R2 (a radius may be 0, a point on the other)
      case 1:  // a unit apart or overlapping
        p.r1 = split(rng);
        p.r2 = e - p.r1 + (kind == 1 ? nudge : 0);
        for (int k = 0; k < 3; ++k) p.d[k] = abc[k];
        break;
      case 2:  // touching inside: |D| = R1 - R2
      case 3:  // inside by a unit, or just cutting through
        p.r2 = radius(rng) / 2;
        p.r1 = p.r2 + e + (kind == 3 ? nudge : 0);
        for (int k = 0; k < 3; ++k) p.d[k] = abc[k];
        break;
      case 4:  // one component off by a unit
        p.r1 = split(rng);
        p.r2 = e - p.r1;
        for (int k = 0; k < 3; ++k) p.d[k] = abc[k];
        p.d[out.size() / 10 % 3] += nudge;
        break;
      case 5:  // well inside, no contact
        p.r1 = radius(rng);
        p.r2 = std::uniform_int_distribution<int64_t>(0, p.r1 / 2)(rng);
        p.d[0] = std::uniform_int_distribution<int64_t>(0, p.r1 - p.r2 - 1)(rng);
        break;
      case 6:  // concentric, or equal
        p.r1 = radius(rng);
        p.r2 = sign(rng) ? p.r1 : radius(rng);
        break;
      case 7:  // on an axis, touching or a unit from it, outside or inside
        p.r1 = radius(rng);
        p.r2 = radius(rng);
        p.d[out.size() / 10 % 3] = (sign(rng) ? p.r1 + p.r2 : std::abs(p.r1 - p.r2)) + nudge * int64_t(sign(rng));
        break;
      default: {  // random
        p.r1 = radius(rng);
        p.r2 = radius(rng);
        std::uniform_int_distribution<int64_t> c(-big, big);
        for (int64_t& d : p.d) d = c(rng) / 2;
      }
    }
    if (p.r1 <= 0 || p.r2 <= 0) continue;  // radii are positive
    out.push_back(p);
  }
  return out;
}

// A signed permutation: a rotation whose products are exact.
Mat3<double> signed_permutation(std::mt19937_64& rng) {
  int axes[3] = {0, 1, 2};
  std::shuffle(axes, axes + 3, rng);
  Mat3<double> m{};
  double det_sign = 1;
  for (int r = 0; r < 3; ++r) {
    const double s = rng() % 2 ? 1.0 : -1.0;
    m.row[r][axes[r]] = s;
    det_sign *= s;
  }
  // The permutation's parity times the signs must be +1.
  const int inversions = (axes[0] > axes[1]) + (axes[0] > axes[2]) + (axes[1] > axes[2]);
  if ((inversions % 2 ? -det_sign : det_sign) < 0) m.row[0][axes[0]] = -m.row[0][axes[0]];
  return m;
}

// One mesh a sphere (an analytic sphere off its model origin, under a scale of 1, 2 or 4 and a
// signed permutation), two objects a pair: world centres and radii come out exactly the integers'.
struct SpherePairScene {
  SceneGeometry geometry;
  std::vector<Pose> poses;
  std::vector<Pair> candidates;
};

SpherePairScene scene_of(const std::vector<IntPair>& pairs, std::mt19937_64& rng) {
  SpherePairScene s;
  std::uniform_int_distribution<int64_t> offset(-(1 << 20), 1 << 20);
  auto add = [&](int64_t r, const int64_t(&c)[3]) {
    const double scale = double(1 << (rng() % 3));
    AnalyticShape shape;
    shape.kind = AnalyticShape::Kind::Sphere;
    for (int k = 0; k < 3; ++k) shape.center[k] = double(offset(rng)) * kUnit;
    shape.radius = double(r) * kUnit / scale;
    s.geometry.meshes.push_back(make_uv_sphere(8, shape.radius));
    s.geometry.shapes.push_back(shape);
    s.geometry.object_mesh.push_back(uint32_t(s.geometry.meshes.size() - 1));
    const Mat3<double> rotation = signed_permutation(rng);
    const Vec3<double> center{double(c[0]) * kUnit, double(c[1]) * kUnit, double(c[2]) * kUnit};
    const Vec3<double> moved = scale * (rotation * shape.center);
    s.poses.push_back(make_similarity_pose(rotation, scale, center - moved));
    EXPECT_EQ(s.poses.back().affine.apply(shape.center), center);  // exact, or the test proves nothing
  };
  for (const IntPair& p : pairs) {
    const int64_t second[3] = {p.base[0] + p.d[0], p.base[1] + p.d[1], p.base[2] + p.d[2]};
    const uint32_t i = uint32_t(s.poses.size());
    add(p.r1, p.base);
    add(p.r2, second);
    s.candidates.push_back({i, i + 1});
  }
  return s;
}

std::vector<bool> decide(const SpherePairScene& s, Precision precision) {
  StrategyOptions options;
  options.precision = precision;
  auto narrow = find_narrow("spheres").make(options);
  narrow->prepare(s.geometry);
  std::vector<Pair> hits;
  narrow->collide(s.poses, s.candidates, hits);
  std::vector<bool> out(s.candidates.size(), false);
  for (const Pair& p : hits) out[p.i / 2] = true;
  EXPECT_EQ(narrow->counters().pairs_tested, s.candidates.size());
  EXPECT_EQ(narrow->counters().triangle_tests, 0u);  // every pair decided as spheres
  return out;
}

TEST(Spheres, EdgePairsFollowTheRuleExactly) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::mt19937_64 rng(seed);
  for (bool hard : {false, true}) {
    const std::vector<IntPair> pairs = edge_pairs(rng, hard, 2000);
    const SpherePairScene s = scene_of(pairs, rng);
    std::size_t meeting = 0, double_errors = 0;
    const std::vector<bool> exact = decide(s, Precision::Exact), filtered = decide(s, Precision::Filtered),
                            in_double = decide(s, Precision::Double);
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const bool truth = pairs[k].meet();
      meeting += truth;
      ASSERT_EQ(exact[k], truth) << "pair " << k << " (kind " << k % 10 << ", hard " << hard << ")";
      ASSERT_EQ(filtered[k], truth) << "pair " << k;
      // Below 2^23 units every square and sum is exact in double.
      if (!hard) {
        ASSERT_EQ(in_double[k], truth) << "pair " << k << " (kind " << k % 10 << ")";
      }
      double_errors += in_double[k] != truth;
    }
    // Neither trivial nor total.
    EXPECT_GT(meeting, pairs.size() / 4) << hard;
    EXPECT_LT(meeting, pairs.size() * 3 / 4) << hard;
    if (hard) RecordProperty("double_errors_on_hard_pairs", int(double_errors));
  }
}

// Float decides the shapes as double does (their tests cost no more in double on a CPU), and
// conservative as exact does: on a scene of shapes alone (spheres, boxes, capsules), the same pairs.
// A pose with shear is refused.
TEST(Spheres, FloatGivesDoublesAnswersConservativeExactsAndGeneralPosesAreRefused) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 200, test::test_frames(3), 2.5);
  scene.mesh_specs[0] = sphere_spec(60, 1.0, true);
  scene.mesh_specs[1] = {{"generator", "cube"}, {"half_side", 0.6}, {"shape", "box"}};
  scene.mesh_specs[2] = {
      {"generator", "capsule"}, {"triangles", 48}, {"radius", 0.4}, {"half_length", 0.5}, {"shape", "capsule"}};
  scene.mesh_specs.resize(3);
  scene.meshes.clear();
  for (const auto& spec : scene.mesh_specs) scene.meshes.push_back(mesh_from_spec(spec, "test", ""));
  for (std::size_t i = 0; i < scene.objects.size(); ++i) scene.objects[i].mesh = uint32_t(i % 3);
  const Replay replay = record(scene);
  for (const char* narrow : {"spheres", "shapes"}) {
    const RunResult in_double = run_replay(replay, config(kReferenceBroad, narrow));
    const RunResult exact = run_replay(replay, config(kReferenceBroad, narrow, Precision::Exact));
    EXPECT_GT(test::total_pairs(in_double), 30u) << narrow;
    EXPECT_EQ(run_replay(replay, config(kReferenceBroad, narrow, Precision::Float)).frames, in_double.frames) << narrow;
    // Conservative: the shapes' pairs exactly, the boxes' on their triangles by obb-tree's bound,
    // which may add a pair within rounding of touching but never drop one.
    const RunResult conservative = run_replay(replay, config(kReferenceBroad, narrow, Precision::Conservative));
    for (std::size_t f = 0; f < exact.frames.size(); ++f)
      EXPECT_TRUE(std::includes(conservative.frames[f].begin(), conservative.frames[f].end(), exact.frames[f].begin(),
                                exact.frames[f].end()))
          << narrow << " frame " << f;
    EXPECT_LE(test::total_pairs(conservative), test::total_pairs(exact) + 2) << narrow;
  }
  std::mt19937_64 rng(1);
  SpherePairScene s = scene_of({IntPair{1 << 20, 1 << 20, {0, 0, 0}, {1 << 20, 0, 0}}}, rng);
  s.poses[1].similarity = false;
  auto narrow = find_narrow("spheres").make({});
  narrow->prepare(s.geometry);
  std::vector<Pair> hits;
  EXPECT_THROW(narrow->collide(s.poses, s.candidates, hits), UnsupportedError);
}

// The distance from a sphere's centre to its tessellation's nearest face plane: the mesh lies in
// the shell from radius - error to radius (its vertices on the sphere, to rounding).
double tessellation_error(const Mesh& mesh, double radius) {
  double nearest = radius;
  for (const Triangle<double>& t : mesh) {
    const Vec3<double> n = cross(t.v[1] - t.v[0], t.v[2] - t.v[0]);
    const double length = std::sqrt(dot(n, n));
    if (length == 0) continue;
    nearest = std::min(nearest, std::fabs(dot(n, t.v[0])) / length);
  }
  return radius - nearest;
}

struct Disagreements {
  std::size_t pairs = 0, sphere_hits = 0, mesh_hits = 0;
  std::size_t sphere_only_near_touching = 0;  // the tessellation inside the sphere misses them
  std::size_t mesh_only_near_inside = 0;      // a larger sphere's chords cut a smaller one just inside it
  std::size_t in_bands = 0;
};

// Brute force's candidates, decided by `spheres` in exact and by the oracle on the tessellations.
// Away from the tessellation's error they must agree both ways: with e = e1 + e2 (each sphere's
// tessellation error, scaled) and a rounding margin m, a pair whose centre distance d lies
// outside [r1 + r2 - e, r1 + r2 + m] and outside [|r1 - r2| - e - m, |r1 - r2| + e + m] is decided
// the same by both. Inside those bands the meshes (inscribed polyhedra) may miss a pair whose
// spheres touch (outer band), or touch where a smaller sphere lies just inside a larger one
// without contact (inner band).
Disagreements compare_with_tessellation(const Replay& replay) {
  const SceneGeometry& g = replay.geometry;
  std::vector<double> error;
  for (std::size_t m = 0; m < g.meshes.size(); ++m) {
    const AnalyticShape shape = g.shape_of_mesh(m);
    EXPECT_EQ(shape.kind, AnalyticShape::Kind::Sphere);
    error.push_back(tessellation_error(g.meshes[m], shape.radius));
  }
  const RunResult spheres = run_replay(replay, config(kReferenceBroad, "spheres", Precision::Exact));
  const RunResult oracle = run_replay(replay, config(kReferenceBroad, kReferenceNarrow, Precision::Exact));
  auto broad = find_broad(kReferenceBroad).make({});
  broad->prepare(g);
  Disagreements out;
  std::vector<Pair> candidates;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    const std::span<const Pose> poses = replay.frame(f);
    broad->find_pairs(poses, candidates);
    for (const Pair& p : candidates) {
      const AnalyticShape a = g.shape_of_mesh(g.object_mesh[p.i]), b = g.shape_of_mesh(g.object_mesh[p.j]);
      const Vec3<double> ca = poses[p.i].affine.apply(a.center), cb = poses[p.j].affine.apply(b.center);
      const long double ra = poses[p.i].scale * a.radius, rb = poses[p.j].scale * b.radius;
      long double d2 = 0;
      for (int k = 0; k < 3; ++k)
        d2 += (static_cast<long double>(ca[k]) - cb[k]) * (static_cast<long double>(ca[k]) - cb[k]);
      const long double d = std::sqrt(d2);
      const long double e = poses[p.i].scale * error[g.object_mesh[p.i]] + poses[p.j].scale * error[g.object_mesh[p.j]];
      const long double margin = 1e-9L * (1 + ra + rb + std::fabs(ca.x) + std::fabs(ca.y) + std::fabs(ca.z));
      const bool outer = d >= ra + rb - e && d <= ra + rb + margin;
      const bool inner = std::fabs(d - std::fabs(ra - rb)) <= e + margin;
      const bool sphere_hit = std::binary_search(spheres.frames[f].begin(), spheres.frames[f].end(), p);
      const bool mesh_hit = std::binary_search(oracle.frames[f].begin(), oracle.frames[f].end(), p);
      ++out.pairs;
      out.sphere_hits += sphere_hit;
      out.mesh_hits += mesh_hit;
      out.in_bands += outer || inner;
      if (!outer && !inner) {
        EXPECT_EQ(sphere_hit, mesh_hit) << "frame " << f << " pair " << p.i << "," << p.j << " d " << double(d) << " r "
                                        << double(ra) << " " << double(rb) << " e " << double(e);
        continue;
      }
      if (sphere_hit && !mesh_hit) {
        EXPECT_TRUE(outer) << "frame " << f << " pair " << p.i << "," << p.j;
        ++out.sphere_only_near_touching;
      }
      if (mesh_hit && !sphere_hit) {
        // The one-sided relation: what the meshes find, the spheres find, but for rounding at
        // touching and a smaller sphere just inside a larger one.
        EXPECT_TRUE(inner || d > ra + rb - margin) << "frame " << f << " pair " << p.i << "," << p.j;
        ++out.mesh_only_near_inside;
      }
    }
  }
  return out;
}

TEST(Spheres, BrownianSpheresAgreeWithTheirTessellationAwayFromItsError) {
  BrownianOptions o;
  o.objects = 300;
  o.triangles = 80;
  o.density = 0.25;
  o.frames = test::test_frames(6);
  o.seed = 7;
  o.analytic_spheres = true;
  const SceneDescription scene = make_brownian(o);
  ASSERT_EQ(scene.geometry().shapes.size(), 1u);
  EXPECT_DOUBLE_EQ(scene.geometry().shapes[0].radius, 1.0);
  const Disagreements equal = compare_with_tessellation(record(scene));
  EXPECT_GT(equal.sphere_hits, 50u);
  // Spheres of one size: the meshes can miss near-touching pairs, never find one the spheres miss.
  EXPECT_GT(equal.sphere_only_near_touching, 0u);
  EXPECT_EQ(equal.mesh_only_near_inside, 0u);
  EXPECT_EQ(equal.mesh_hits + equal.sphere_only_near_touching, equal.sphere_hits);

  // Of many sizes: small spheres inside large ones too.
  SceneDescription sizes = scene;
  for (std::size_t i = 0; i < sizes.objects.size(); ++i) sizes.objects[i].scale *= 0.2 + 1.6 * uniform(3, i, 0);
  const Disagreements mixed = compare_with_tessellation(record(sizes));
  EXPECT_GT(mixed.sphere_hits, 50u);
  for (const auto& [name, d] : {std::pair{"one_size", equal}, std::pair{"many_sizes", mixed}})
    RecordProperty(name, "candidates " + std::to_string(d.pairs) + ", in the bands " + std::to_string(d.in_bands) +
                             ", spheres " + std::to_string(d.sphere_hits) + ", meshes " + std::to_string(d.mesh_hits) +
                             ", spheres only " + std::to_string(d.sphere_only_near_touching) + ", meshes only " +
                             std::to_string(d.mesh_only_near_inside));
}

// Pairs with a mesh on either side go to obb-tree: on a scene where half the meshes are analytic
// spheres, `spheres` gives obb-tree's answers on every pair that is not two spheres.
TEST(Spheres, PairsWithAMeshGoToTheObbTree) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 150, 4);
  scene.mesh_specs[0]["shape"] = "sphere";  // the spheres analytic; cubes, tori and blobs meshes
  const Replay replay = record(scene);
  ASSERT_EQ(replay.geometry.shapes.size(), scene.meshes.size());
  for (Precision p : {Precision::Double, Precision::Exact}) {
    const RunResult spheres = run_replay(replay, config(kReferenceBroad, "spheres", p));
    const RunResult tree = run_replay(replay, config(kReferenceBroad, "obb-tree", p));
    std::size_t mesh_pairs = 0;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      auto meshes_only = [&](const std::vector<Pair>& pairs) {
        std::vector<Pair> out;
        for (const Pair& q : pairs)
          if (replay.geometry.object_mesh[q.i] != 0 || replay.geometry.object_mesh[q.j] != 0) out.push_back(q);
        return out;
      };
      EXPECT_EQ(meshes_only(spheres.frames[f]), meshes_only(tree.frames[f])) << "frame " << f;
      mesh_pairs += meshes_only(tree.frames[f]).size();
    }
    EXPECT_GT(mesh_pairs, 0u);
  }
}

TEST(Spheres, SceneJsonReadsAndWritesTheShape) {
  const nlohmann::json doc = {{"meshes",
                               {{{"generator", "sphere"}, {"triangles", 24}, {"radius", 2.5}, {"shape", "sphere"}},
                                {{"generator", "sphere"}, {"triangles", 24}},
                                {{"generator", "cube"}}}},
                              {"objects", {{{"mesh", 0}}, {{"mesh", 1}}, {{"mesh", 2}}}}};
  const SceneDescription scene = parse_scene_json(doc, "test", "", mesh_from_spec);
  const SceneGeometry g = scene.geometry();
  ASSERT_EQ(g.shapes.size(), 3u);
  EXPECT_EQ(g.shapes[0].kind, AnalyticShape::Kind::Sphere);
  EXPECT_EQ(g.shapes[0].radius, 2.5);
  EXPECT_EQ(g.shapes[1].kind, AnalyticShape::Kind::Mesh);
  EXPECT_EQ(g.shape_of_mesh(2).kind, AnalyticShape::Kind::Mesh);
  EXPECT_EQ(scene_to_json(scene)["meshes"][0]["shape"], "sphere");
  const SceneDescription again = parse_scene_json(scene_to_json(scene), "again", "", mesh_from_spec);
  EXPECT_EQ(again.geometry().shapes[0].radius, 2.5);

  // Without a shape, no shapes: every mesh a Mesh, as before.
  nlohmann::json plain = doc;
  plain["meshes"][0].erase("shape");
  EXPECT_TRUE(parse_scene_json(plain, "plain", "", mesh_from_spec).geometry().shapes.empty());
  nlohmann::json bad = doc;
  bad["meshes"][0]["shape"] = "cube";
  EXPECT_THROW(parse_scene_json(bad, "bad", "", mesh_from_spec), InputError);
  bad = doc;
  bad["meshes"][2]["shape"] = "sphere";
  EXPECT_THROW(parse_scene_json(bad, "bad", "", mesh_from_spec), InputError);
}

}  // namespace
}  // namespace collide
