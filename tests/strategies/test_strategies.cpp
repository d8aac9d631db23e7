// Every strategy against the reference (brute-force x all-triangles) on fresh random scenes, as
// FCL's tests do with its naive manager; broad phases also against brute force's candidates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/tri_tri.hpp"
#include "pipeline/census.hpp"
#include "strategies/broad/cell_sweep/cell_sweep.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;
using test::record;
using test::reference_config;

std::vector<Pair> sorted(std::vector<Pair> v) {
  std::sort(v.begin(), v.end());
  return v;
}

// All broad phases see the same frames in order (linked-list keeps state between them).
void expect_same_candidates(const Replay& replay, BoundsKind bounds, int sweep_axis = -1,
                            const GivenOptions& own = {}) {
  StrategyOptions options;
  options.bounds = bounds;
  options.values = own;
  options.values["sweep-axis"] = std::to_string(sweep_axis);
  auto reference = find_broad(kReferenceBroad).make(options);
  reference->prepare(replay.geometry);
  std::vector<std::unique_ptr<BroadPhase>> others;
  std::vector<std::string> names;
  for (const auto& s : broad_strategies()) {
    // Peers pair their own boxes: Peers.BroadPhasesKeepEveryContact holds them to every contact.
    if (!test::runs_here(s) || s.peer) continue;
    others.push_back(s.make(options));
    others.back()->prepare(replay.geometry);
    names.push_back(s.name);
  }
  std::vector<Pair> expected, got;
  std::size_t total = 0;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    reference->find_pairs(replay.frame(f), expected);
    expected = sorted(expected);
    total += expected.size();
    for (std::size_t k = 0; k < others.size(); ++k) {
      others[k]->find_pairs(replay.frame(f), got);
      for (const Pair& p : got) ASSERT_LT(p.i, p.j) << names[k] << " emitted a non-canonical pair";
      got = sorted(got);
      ASSERT_TRUE(std::adjacent_find(got.begin(), got.end()) == got.end())
          << names[k] << " emitted a pair twice in frame " << f;
      ASSERT_EQ(got, expected) << names[k] << " frame " << f;
    }
  }
  EXPECT_GT(total, replay.frame_count()) << "the scene must produce candidates";
}

TEST(BroadPhase, EveryStrategyFindsBruteForceCandidates) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 300, 12, 1.5));
  expect_same_candidates(replay, BoundsKind::Cube);
  expect_same_candidates(replay, BoundsKind::Tight);
  for (int axis : {0, 1, 2}) expect_same_candidates(replay, BoundsKind::Cube, axis);  // a fixed sweep axis
}

TEST(BroadPhase, FastMotionReordersEndpointsHeavily) {
  // Large random jumps every frame: the linked lists are mostly out of order each time.
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription scene = test::random_scene(seed, 200, 10, 2.0);
  scene.motion = MotionModel::Brownian;
  scene.brownian_sigma = 3.0;
  expect_same_candidates(record(scene), BoundsKind::Cube);
}

TEST(BroadPhase, SortSweepRepairingThePreviousOrderFindsBruteForceCandidates) {
  // Coherent motion (few boxes pass each other), large jumps (most do, the repair's worst case),
  // and a fixed axis as well as the largest spread's (whose change sorts afresh).
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneDescription fast = test::random_scene(seed, 200, 10, 2.0);
  fast.motion = MotionModel::Brownian;
  fast.brownian_sigma = 3.0;
  for (const Replay& replay : {record(test::random_scene(seed, 300, 12, 1.5)), record(fast)})
    for (int axis : {-1, 1}) expect_same_candidates(replay, BoundsKind::Cube, axis, {{"order", "previous"}});
}

TEST(BroadPhase, AwkwardLayoutsGiveBruteForceCandidates) {
  // Degenerate spans and extreme scales strain grids and quantized keys (cell-sweep) most.
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const auto& [name, replay] : test::awkward_layouts(seed)) {
    SCOPED_TRACE(name);
    expect_same_candidates(replay, BoundsKind::Cube);
    expect_same_candidates(replay, BoundsKind::Cube, 2);
    expect_same_candidates(replay, BoundsKind::Cube, -1, {{"large-boxes", "in-grid"}});
  }
}

// The cell sweeps leave out of their grid only a few boxes, only where that narrows the columns
// fourfold, and never all of them.
TEST(CellSweep, LeavesOutOnlyAFewMuchLargerBoxes) {
  const LargeBoxPolicy policy{};
  const auto extent_of = [](double largest) {
    FrameExtent e{};
    for (int k = 0; k < 3; ++k) e.extent[k] = largest;
    return e;
  };
  const auto box_of = [](double side) { return Aabb{{0, 0, 0}, {side, side, side}}; };
  uint32_t bins[cells::kSizeBins] = {};
  bins[cells::size_bin(box_of(1.5))] = 100000;
  bins[cells::size_bin(box_of(400))] = 1;
  LargeBoxes large = large_boxes(bins, 100001, extent_of(400), policy);
  EXPECT_EQ(large.count, 1u);
  EXPECT_EQ(large.from_bin, cells::size_bin(box_of(400)));
  EXPECT_GE(large.grid_bound, 1.5);
  EXPECT_LT(large.grid_bound, 400);
  // The grid keeps the rest: its columns sized for them, the large box keyed past every other.
  FrameExtent whole = extent_of(400);
  for (int k = 0; k < 3; ++k) whole.hi[k] = 1000;
  const CellPlan plan = plan_cells(whole, 100001, 0, large);
  EXPECT_LT(plan.width[0], 20);  // 64 columns across 1000: the small boxes' size does not bound them
  EXPECT_GE(plan_cells(whole, 100001, 0).width[0], 400);
  EXPECT_EQ(cell_sweep_key(plan, box_of(400)), cells::large_key(plan));
  EXPECT_LT(cell_sweep_key(plan, Aabb{{999, 999, 999}, {1000, 1000, 1000}}), cells::large_key(plan));
  // Too many large boxes, not much larger ones, or nothing left to grid: none left out.
  bins[cells::size_bin(box_of(400))] = policy.most + 1;
  EXPECT_EQ(large_boxes(bins, 100033, extent_of(400), policy).count, 0u);
  bins[cells::size_bin(box_of(400))] = 0;
  bins[cells::size_bin(box_of(2.5))] = 3;
  EXPECT_EQ(large_boxes(bins, 100003, extent_of(2.5), policy).count, 0u);
  uint32_t only[cells::kSizeBins] = {};
  only[cells::size_bin(box_of(9))] = 20;
  EXPECT_EQ(large_boxes(only, 20, extent_of(9), policy).count, 0u);
  EXPECT_EQ(cells::size_bin(box_of(0)), 0);
  EXPECT_EQ(cells::size_bin(box_of(1e300)), cells::kSizeBins - 1);
}

// gpu-cell-sweep's one block sizes its column-start table by cells::column_bits: no plan may have
// more columns, whatever the spread and box sizes (none, one box, boxes wider than the spread);
// nor more columns than boxes, since position k finds column k's start (mark_column_starts);
// nor keys beyond the bits that the sort covers.
TEST(CellPlan, ColumnsStayWithinTheirBits) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  uint64_t draw = 0;
  const auto draw_uniform = [&] { return uniform(seed, draw++, 0); };
  for (uint32_t n : {1u, 2u, 31u, 32u, 33u, 1000u, 4095u, 4096u, 4097u, 1u << 20, 1u << 24})
    for (int trial = 0; trial < 200; ++trial) {
      FrameExtent e{};
      for (int k = 0; k < 3; ++k) {
        e.lo[k] = (draw_uniform() - 0.5) * 1e3;
        const double span = trial % 7 == 0 ? 0.0 : std::pow(10.0, 6 * draw_uniform() - 2);
        e.hi[k] = e.lo[k] + span;
        e.extent[k] = trial % 5 == 0 ? 0.0
                                     : span * std::pow(10.0, 4 * draw_uniform() - 4) * (trial % 11 == 0 ? 100 : 1);
        e.sum[k] = n * (e.lo[k] + e.hi[k]) / 2;
        e.sum_sq[k] = n * e.lo[k] * e.lo[k];
      }
      for (int axis : {-1, 0, 1, 2}) {
        const CellPlan p = plan_cells(e, n, axis);
        ASSERT_LE(cells::column_count(p), 1u << cells::column_bits(n)) << n << " boxes, trial " << trial;
        ASSERT_LE(uint64_t(p.cells[0]) * uint64_t(p.cells[1]), cells::column_count(p));
        ASSERT_LE(cells::column_count(p), n) << n << " boxes, trial " << trial;
        // Every key lies below 2^key_bits, which is all the GPU's sort covers; the sweep axis
        // keeps 16 levels a box or more.
        ASSERT_EQ(p.column_bits + p.x_bits, cells::key_bits(n));
        ASSERT_GE(uint64_t(1) << p.x_bits << p.column_bits, std::min<uint64_t>(16 * uint64_t(n), uint64_t(1) << 32));
        Aabb corner;
        corner.lo = corner.hi = {e.hi[0] + 1, e.hi[1] + 1, e.hi[2] + 1};  // past the extent: the largest key
        ASSERT_LT(uint64_t(cell_sweep_key(p, corner)), uint64_t(1) << cells::key_bits(n))
            << n << " boxes, trial " << trial;
      }
    }
}

// Finite coordinates whose squares overflow (1e200) make infinite boxes (their bounding sphere's
// radius): an infinite spread and extent still plan columns within their bits, and cell-sweep
// still finds brute force's pairs.
TEST(CellPlan, InfiniteExtentsPlanColumnsWithinTheirBits) {
  for (uint32_t n : {2u, 1000u, 1u << 20}) {
    FrameExtent e{};
    for (int k = 0; k < 3; ++k) {
      e.lo[k] = -HUGE_VAL;
      e.hi[k] = HUGE_VAL;
      e.extent[k] = HUGE_VAL;
    }
    const CellPlan p = plan_cells(e, n, 0);
    EXPECT_GE(p.cells[0], 1) << n << " boxes";
    EXPECT_GE(p.cells[1], 1) << n << " boxes";
    EXPECT_LE(cells::column_count(p), 1u << cells::column_bits(n)) << n << " boxes";
    EXPECT_EQ(p.column_bits + p.x_bits, cells::key_bits(n)) << n << " boxes";
  }
  Replay replay;
  replay.geometry.meshes = {{Triangle<double>{{{0, 0, 0}, {1e200, 0, 0}, {0, 1, 0}}}}, make_cube(0.5)};
  replay.geometry.object_mesh = {0, 0, 1, 1};
  for (const double x : {0.0, 0.5, 10.0, 10.5})
    replay.poses.push_back(make_similarity_pose(Mat3<double>::identity(), 1.0, {x, 0, 0}));
  std::vector<Pair> expected, found;
  std::unique_ptr<BroadPhase> brute = find_broad("brute-force").make(StrategyOptions{});
  std::unique_ptr<BroadPhase> cell = find_broad("cell-sweep").make(StrategyOptions{});
  brute->prepare(replay.geometry);
  cell->prepare(replay.geometry);
  brute->find_pairs(replay.frame(0), expected);
  cell->find_pairs(replay.frame(0), found);
  std::sort(expected.begin(), expected.end());
  std::sort(found.begin(), found.end());
  EXPECT_EQ(found, expected);
  EXPECT_EQ(expected.size(), 6u);  // the infinite boxes meet every box
}

// Every column's start is the first sorted position in it or a later column, whatever runs of
// empty columns lie before, between and after the used ones (one column, all in one, sparse).
TEST(CellPlan, ColumnStartsAreEachColumnsFirstPosition) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  uint64_t draw = 0;
  for (uint32_t n : {1u, 2u, 33u, 4096u, 100000u})
    for (int used : {1, 3, 1000}) {
      FrameExtent e{};
      for (int k = 0; k < 3; ++k) e.hi[k] = 1000;
      const CellPlan p = plan_cells(e, n, 0);
      const uint32_t columns = cells::column_count(p);
      // `used` columns spaced evenly over the plan's, so that empty runs lie between them and after.
      const uint32_t spread = std::min<uint32_t>(used, columns), step = columns / spread;
      std::vector<uint32_t> keys(n);
      for (auto& key : keys) {
        const auto column = uint32_t((1 - uniform(seed, draw++, 0)) * spread) * step;  // [0, 1)
        const auto within = uint32_t((1 - uniform(seed, draw++, 0)) * double(uint64_t(1) << p.x_bits));
        key = uint32_t((uint64_t(column) << p.x_bits) | within);
      }
      std::sort(keys.begin(), keys.end());
      std::vector<uint32_t> starts(columns + 1, ~0u);
      for (uint32_t k = 0; k < n; ++k) mark_column_starts(k, keys.data(), n, p, starts.data());
      uint32_t first = 0;
      for (uint32_t c = 0; c <= columns; ++c) {
        while (first < n && cells::column_of_key(p, keys[first]) < c) ++first;
        ASSERT_EQ(starts[c], first) << "column " << c << " of " << columns << ", " << n << " keys in " << used
                                    << " columns";
      }
    }
}

TEST(BroadPhase, BoxesThatOnlyTouchAreCandidates) {
  // Cubes of half side 1 centred on a lattice of spacing 2: neighbours share faces exactly.
  Replay replay;
  replay.geometry.meshes = {mesh_from_spec({{"generator", "cube"}, {"half_side", 1.0}}, "test", "")};
  for (int k = 0; k < 27; ++k) {
    replay.geometry.object_mesh.push_back(0);
    replay.poses.push_back(
        make_similarity_pose(Mat3<double>::identity(), 1.0, {2.0 * (k % 3), 2.0 * (k / 3 % 3), 2.0 * (k / 9)}));
  }
  for (const auto& s : broad_strategies()) {
    if (!test::runs_here(s) || s.peer) continue;
    StrategyOptions options;
    options.bounds = BoundsKind::Tight;
    auto broad = s.make(options);
    broad->prepare(replay.geometry);
    std::vector<Pair> pairs;
    broad->find_pairs(replay.frame(0), pairs);
    // Every two cubes whose lattice cells are at most one step apart on every axis touch.
    EXPECT_EQ(pairs.size(), 158u) << s.name;  // the count of touching lattice neighbours, checked below
  }
  std::size_t touching = 0;
  for (int a = 0; a < 27; ++a)
    for (int b = a + 1; b < 27; ++b)
      touching += std::abs(a % 3 - b % 3) <= 1 && std::abs(a / 3 % 3 - b / 3 % 3) <= 1 && std::abs(a / 9 - b / 9) <= 1;
  EXPECT_EQ(touching, 158u);
}

struct Combination {
  std::string broad, narrow;
  TriTest test;
  BoundsKind bounds;
};

/// `peer_narrows`: with the peers' narrow phases too, which hold to the reference only where no
/// pair is within their tolerances of touching (tests/test_peers.cpp).
std::vector<Combination> every_cpu_combination(bool peer_narrows) {
  std::vector<Combination> out;
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies())
      if (b.device == Device::Cpu && n.device == Device::Cpu && (peer_narrows || !n.peer)) {
        // Peers ignore our triangle test and box kind: one combination each.
        if (b.peer || n.peer) {
          out.push_back({b.name, n.name, TriTest::Sat, BoundsKind::Cube});
          continue;
        }
        for (TriTest t : {TriTest::Sat, TriTest::Moller})
          for (BoundsKind k : {BoundsKind::Cube, BoundsKind::Tight}) out.push_back({b.name, n.name, t, k});
      }
  return out;
}

TEST(Pipeline, EveryCombinationEqualsTheReferenceOnRandomScenes) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (int scene_index = 0; scene_index < 2; ++scene_index) {
    const Replay replay = record(test::random_scene(seed + scene_index, 150, 8, 1.0 + scene_index));
    const RunResult reference = run_replay(replay, reference_config());
    std::size_t candidates = 0, hits = 0;
    for (std::size_t f = 0; f < reference.frames.size(); ++f) {
      candidates += reference.stats[f].candidates;
      hits += reference.frames[f].size();
    }
    // The hit rate must be neither trivial nor total, or agreement would prove little.
    ASSERT_GT(candidates, 0u);
    const double rate = double(hits) / double(candidates);
    EXPECT_GT(rate, 0.10) << "scene " << scene_index;
    EXPECT_LT(rate, 0.90) << "scene " << scene_index;
    for (const Combination& c : every_cpu_combination(false)) {
      const RunResult run = run_replay(replay, config(c.broad, c.narrow, Precision::Double, c.test, c.bounds));
      for (std::size_t f = 0; f < run.frames.size(); ++f)
        ASSERT_EQ(run.frames[f], reference.frames[f])
            << c.broad << " x " << c.narrow << " frame " << f << " scene " << scene_index;
    }
  }
}

TEST(Pipeline, FloatObbTreeEqualsFloatAllTriangles) {
  // Both move triangles with the same float transform, so their answers must match exactly.
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 6));
  const RunResult expected = run_replay(replay, config("brute-force", "all-triangles", Precision::Float));
  const RunResult got = run_replay(replay, config("linked-list", "obb-tree", Precision::Float));
  EXPECT_EQ(got.frames, expected.frames);
}

TEST(Pipeline, ObbTreeDoesFarFewerTriangleTestsThanAllTriangles) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 4));
  const RunResult tree = run_replay(replay, config("sort-sweep", "obb-tree"));
  const RunResult all = run_replay(replay, config("sort-sweep", "all-triangles"));
  EXPECT_GT(tree.counters.box_tests, 0u);
  EXPECT_LT(tree.counters.triangle_tests * 5, all.counters.triangle_tests);
}

// A sheared pose: the OBB tree cannot take it, all-triangles must get it right.
TEST(Pipeline, ShearedPosesAreRejectedOrHandledExactly) {
  for (double x : {3.4, 3.6}) {
    const Replay replay = test::sheared_cube_and_cube(x);
    EXPECT_FALSE(replay.poses[0].similarity);
    // Ground truth in world coordinates, triangle by triangle.
    bool world_contact = false;
    for (const auto& ta : replay.geometry.meshes[0])
      for (const auto& tb : replay.geometry.meshes[0])
        world_contact = world_contact ||
                        triangles_intersect_sat(replay.poses[0].affine.apply(ta), replay.poses[1].affine.apply(tb));
    EXPECT_EQ(world_contact, x < 3.5);
    for (const auto& b : broad_strategies()) {
      if (!test::runs_here(b)) continue;
      if (b.peer) {  // peers move objects rigidly
        EXPECT_THROW(run_replay(replay, config(b.name, "all-triangles")), UnsupportedError) << b.name;
        continue;
      }
      const RunResult run = run_replay(replay, config(b.name, "all-triangles"));
      EXPECT_EQ(!run.frames[0].empty(), world_contact) << b.name << " x=" << x;
    }
    try {
      run_replay(replay, config("linked-list", "obb-tree"), "test.trans");
      ADD_FAILURE() << "obb-tree accepted a sheared pose";
    } catch (const UnsupportedError& e) {
      EXPECT_NE(std::string(e.what()).find("test.trans: frame 0 object 0"), std::string::npos) << e.what();
    }
  }
}

TEST(Pipeline, NestedObjectsDoNotCollide) {
  // A small sphere inside a large one, no surface contact: not a collision (as V-Collide and RAPID).
  Replay replay;
  replay.geometry.meshes = {make_uv_sphere(200, 1.0)};
  replay.geometry.object_mesh = {0, 0};
  replay.poses = {make_similarity_pose(Mat3<double>::identity(), 5.0, {0, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {0.5, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 5.0, {0, 0, 0}),
                  make_similarity_pose(Mat3<double>::identity(), 1.0, {4.5, 0, 0})};
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies()) {
      if (!test::runs_here(b) || !test::runs_here(n)) continue;
      const RunResult run = run_replay(replay, config(b.name, n.name));
      EXPECT_TRUE(run.frames[0].empty()) << b.name << " x " << n.name << ": nested";
      EXPECT_EQ(run.frames[1], (std::vector<Pair>{{0, 1}})) << b.name << " x " << n.name << ": poking out";
    }
}

TEST(VCollideSample, EveryStrategyAgreesWithTheReference) {
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  const Replay replay = load_vcollide(dir + "/obj20.inp", dir + "/trans", 20);
  ASSERT_EQ(replay.frame_count(), 100u);
  const RunResult reference = run_replay(replay, reference_config());
  const std::size_t pairs = test::total_pairs(reference);
  EXPECT_GT(pairs, 0u);
  for (Precision p : {Precision::Double, Precision::Float})
    for (const Combination& c : every_cpu_combination(true)) {
      // The modes a strategy lists: peers compute in double only, spheres in neither float nor conservative.
      const std::vector<Precision>& modes = find_narrow(c.narrow).precisions;
      if (std::find(modes.begin(), modes.end(), p) == modes.end()) continue;
      const RunResult run = run_replay(replay, config(c.broad, c.narrow, p, c.test, c.bounds));
      EXPECT_EQ(run.frames, reference.frames) << c.broad << " x " << c.narrow << " " << to_string(p);
    }
  // The exact oracle agrees with the double reference on the real input.
  EXPECT_EQ(run_replay(replay, config(kReferenceBroad, kReferenceNarrow, Precision::Exact)).frames, reference.frames);
}

// The census walks every candidate as all-triangles does: the candidates it finds in contact are
// the pairs all-triangles reports, in float and in double, and its counts add up per candidate.
TEST(Census, CollidingCandidatesAreAllTrianglesPairs) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const Replay replay = record(test::random_scene(seed, 150, 8));
  for (Precision precision : {Precision::Float, Precision::Double}) {
    const RunResult run = run_replay(replay, config("cell-sweep", "all-triangles", precision));
    auto broad = find_broad("cell-sweep").make(StrategyOptions{});
    broad->prepare(replay.geometry);
    CensusWalk walk(replay.geometry, precision, TriTest::Sat);
    std::vector<Pair> candidates;
    std::size_t pairs = 0, expected_candidates = 0, rows = 0;
    for (std::size_t f = 0; f < replay.frame_count(); ++f) {
      broad->find_pairs(replay.frame(f), candidates);
      walk.add_frame(replay.frame(f), candidates);
      for (const Pair& p : candidates) rows += replay.geometry.mesh_of(p.j).size();
      pairs += run.frames[f].size();
      expected_candidates += run.stats[f].candidates;
    }
    const WalkCensus& census = walk.census();
    EXPECT_EQ(census.frames, replay.frame_count());
    EXPECT_EQ(census.candidates, expected_candidates);
    EXPECT_EQ(census.colliding, pairs) << to_string(precision);
    ASSERT_GT(pairs, 0u);
    ASSERT_LT(pairs, census.candidates) << "some candidates must miss, or the census proves little";
    EXPECT_EQ(census.sums.rows, rows);
    EXPECT_LE(census.sums.rows_kept, census.sums.rows);
    EXPECT_LE(census.sums.walk_rows, census.sums.rows);
    EXPECT_GE(census.sums.contacts, census.colliding);
    EXPECT_GE(double(census.max_walk_tests), census.mean_walk_tests());
    // all-triangles counts the walk's settled triangle pairs, each missed row a whole row of a's.
    EXPECT_LE(census.sums.walk_box_tests, run.counters.triangle_tests);
  }
  EXPECT_THROW(CensusWalk(replay.geometry, Precision::Exact, TriTest::Sat), UnsupportedError);
}

TEST(Registry, NamesAreUniqueAndLookupsFailClearly) {
  std::set<std::string> names;
  for (const auto& s : broad_strategies()) EXPECT_TRUE(names.insert("broad:" + s.name).second);
  for (const auto& s : narrow_strategies()) EXPECT_TRUE(names.insert("narrow:" + s.name).second);
  StrategyOptions bad_axis;
  bad_axis.values["sweep-axis"] = "3";
  for (const char* sweep : {"sort-sweep", "cell-sweep"})
    EXPECT_THROW(find_broad(sweep).make(bad_axis), UnsupportedError) << sweep;
  EXPECT_NO_THROW(find_broad(kReferenceBroad));
  EXPECT_NO_THROW(find_narrow(kReferenceNarrow));
  try {
    find_broad("bubble");
    ADD_FAILURE();
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("linked-list"), std::string::npos);
  }
}

}  // namespace
}  // namespace collide
