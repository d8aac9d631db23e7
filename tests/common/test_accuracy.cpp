// Speed against accuracy: the exact oracle against the scenes whose answer is known by
// construction, and float and double against the oracle within what the README documents for
// them. The GPU narrow phases are held to the CPU's answers at the same precision in
// test_gpu_narrow.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <cmath>

#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "collide/precision_choice.hpp"
#include "collide/random.hpp"
#include "generators/extreme.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;

bool collides(const ExtremeScene& s, const std::string& narrow, Precision p) {
  return !run_replay(s.replay, config(kReferenceBroad, narrow, p)).frames[0].empty();
}

// Scenes whose gap is below float's resolution at the objects' size (2^-24 relative).
bool below_float_resolution(const ExtremeScene& s) {
  for (const char* gap : {"2^-30", "2^-40", "2^-50"})
    if (s.name.find(gap) != std::string::npos) return true;
  return false;
}

TEST(Accuracy, ScenesCoverEveryFamilyAndKnowMostAnswers) {
  std::set<std::string> families, names;
  std::size_t known = 0;
  for (const ExtremeScene& s : extreme_scenes()) {
    families.insert(s.family);
    EXPECT_TRUE(names.insert(s.name).second) << s.name << " twice";
    EXPECT_EQ(s.replay.geometry.object_count(), 2u) << s.name;
    EXPECT_EQ(s.replay.frame_count(), 1u) << s.name;
    known += s.collide.has_value();
  }
  EXPECT_EQ(families, (std::set<std::string>{"far", "scale", "gap", "touching", "coplanar", "degenerate", "sliver",
                                             "nested", "rotated"}));
  EXPECT_GT(known, 30u);
  EXPECT_THROW(find_extreme_scene("no-such-scene"), UnsupportedError);
}

TEST(Accuracy, ExactOracleGivesEveryAnswerKnownByConstruction) {
  for (const ExtremeScene& s : extreme_scenes())
    if (s.collide) {
      EXPECT_EQ(collides(s, kReferenceNarrow, Precision::Exact), *s.collide) << s.name;
    }
}

TEST(Accuracy, DoubleIsExactWhereCoordinatesAreAndFloatOnlyMergesTinyGaps) {
  std::size_t merged_by_float = 0;
  for (const ExtremeScene& s : extreme_scenes()) {
    const bool truth = collides(s, kReferenceNarrow, Precision::Exact);
    for (const char* narrow : {"obb-tree", "all-triangles"}) {
      const bool in_double = collides(s, narrow, Precision::Double), in_float = collides(s, narrow, Precision::Float);
      if (s.family != "rotated") {
        // Exactly representable scenes: double makes no error at all; float makes only false
        // positives, where a gap is below its resolution.
        EXPECT_EQ(in_double, truth) << s.name << " " << narrow;
        if (below_float_resolution(s)) {
          EXPECT_TRUE(in_float || !truth) << s.name << " " << narrow << ": float missed a contact";
          merged_by_float += in_float && !truth;
        } else {
          EXPECT_EQ(in_float, truth) << s.name << " " << narrow;
        }
      } else if (s.name.find("gap-2^-10") != std::string::npos || s.name.find("gap-2^-20") != std::string::npos ||
                 s.name.find("separate") != std::string::npos || s.name.find("beside") != std::string::npos ||
                 s.name.find("nested") != std::string::npos) {
        // Rotated copies round every coordinate: only answers decided within rounding (touching,
        // coplanar, gaps below the precision) may differ from the oracle's; clear ones may not.
        EXPECT_EQ(in_double, truth) << s.name << " " << narrow;
        EXPECT_EQ(in_float, truth) << s.name << " " << narrow;
      }
    }
  }
  // The study must show float's limit, or it would prove little: gaps of 2^-30 at size 1 vanish.
  EXPECT_GT(merged_by_float, 0u);
}

// Cubes touching face to face, edge to edge or vertex to vertex, or 2^-10 of their size apart,
// turned by a random rotation, scaled and moved far out: rounding decides the touching ones.
Replay random_touching_pair(uint64_t seed, int k, bool gap) {
  const double angle = 6.283185307179586 * uniform(seed, k, 0);
  Vec3<double> axis{normal(seed, k, 1), normal(seed, k, 3), normal(seed, k, 5)};
  axis = (1 / std::sqrt(dot(axis, axis))) * axis;
  const double c = std::cos(angle), sn = std::sin(angle), t = 1 - c;
  const Mat3<double> r{
      {{t * axis.x * axis.x + c, t * axis.x * axis.y - sn * axis.z, t * axis.x * axis.z + sn * axis.y},
       {t * axis.x * axis.y + sn * axis.z, t * axis.y * axis.y + c, t * axis.y * axis.z - sn * axis.x},
       {t * axis.x * axis.z - sn * axis.y, t * axis.y * axis.z + sn * axis.x, t * axis.z * axis.z + c}}};
  const double scale = std::ldexp(1.0, int(random_bits(seed, k, 7) % 21) - 10);
  const double reach = std::pow(10.0, double(random_bits(seed, k, 8) % 7));  // offsets up to 1e6
  const Vec3<double> offset{reach * uniform(seed, k, 9), reach * uniform(seed, k, 10), reach * uniform(seed, k, 11)};
  const Vec3<double> touch[3] = {{2, 0.5, 0.25}, {2, 2, 0.5}, {2, 2, 2}};
  Vec3<double> local = touch[k % 3];
  if (gap) local.x += 0x1p-10;
  Replay replay;
  replay.geometry.meshes = {make_cube(1.0)};
  replay.geometry.object_mesh = {0, 0};
  replay.poses = {make_similarity_pose(r, scale, offset), make_similarity_pose(r, scale, offset + scale * (r * local))};
  return replay;
}

TEST(Accuracy, ConservativeNeverMissesWhatTheOracleSees) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  std::size_t oracle_contacts = 0, double_misses = 0;
  for (int k = 0; k < 300; ++k) {
    const Replay touching = random_touching_pair(seed, k, false), apart = random_touching_pair(seed, k, true);
    const auto hit = [](const Replay& r, Precision p) {
      return !run_replay(r, config(kReferenceBroad, kReferenceNarrow, p)).frames[0].empty();
    };
    const bool truth = hit(touching, Precision::Exact);
    oracle_contacts += truth;
    double_misses += truth && !hit(touching, Precision::Double);
    if (truth) {
      EXPECT_TRUE(hit(touching, Precision::Conservative)) << "trial " << k << ": a contact missed";
    }
    // A gap of 2^-10 of the size is far beyond the bound: the conservative mode must see it.
    EXPECT_FALSE(hit(apart, Precision::Exact)) << "trial " << k;
    EXPECT_FALSE(hit(apart, Precision::Conservative)) << "trial " << k << ": a clear gap reported";
  }
  // Rounding must have made the oracle see contacts, and double miss some of them (about one in
  // six here), or the check would prove little.
  EXPECT_GT(oracle_contacts, 30u);
  EXPECT_GT(double_misses, 0u);
  RecordProperty("double_misses", int(double_misses));
}

TEST(Accuracy, FilteredGivesTheOraclesAnswersAndSendsFewTestsToIt) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (const ExtremeScene& s : extreme_scenes())
    EXPECT_EQ(collides(s, kReferenceNarrow, Precision::Filtered), collides(s, kReferenceNarrow, Precision::Exact))
        << s.name;
  for (int k = 0; k < 100; ++k)
    for (bool gap : {false, true}) {
      const Replay r = random_touching_pair(seed, k, gap);
      EXPECT_EQ(run_replay(r, config(kReferenceBroad, kReferenceNarrow, Precision::Filtered)).frames,
                run_replay(r, config(kReferenceBroad, kReferenceNarrow, Precision::Exact)).frames)
          << "trial " << k << (gap ? " apart" : " touching");
    }
  // On an ordinary scene the filter decides almost every triangle pair itself.
  const Replay scene = test::record(test::random_scene(seed, 60, 2, 1.5));
  const RunResult filtered = run_replay(scene, config(kReferenceBroad, kReferenceNarrow, Precision::Filtered));
  const RunResult exact = run_replay(scene, config(kReferenceBroad, kReferenceNarrow, Precision::Exact));
  EXPECT_EQ(filtered.frames, exact.frames);
  ASSERT_GT(filtered.counters.triangle_tests, 0u);
  EXPECT_LT(filtered.counters.escalated_tests * 10, filtered.counters.triangle_tests);
  // The float stage decides most itself; the double stage gets only what float passed on.
  EXPECT_LT(filtered.counters.refined_tests * 2, filtered.counters.triangle_tests);
  EXPECT_LE(filtered.counters.escalated_tests, filtered.counters.refined_tests);
  std::printf("filtered: %llu triangle tests, %llu to double, %llu to exact\n",
              (unsigned long long)filtered.counters.triangle_tests, (unsigned long long)filtered.counters.refined_tests,
              (unsigned long long)filtered.counters.escalated_tests);
  EXPECT_EQ(exact.counters.escalated_tests, exact.counters.triangle_tests);  // the oracle decides every test itself
}

// The tree walk in the bounded modes: its widened boxes prune no box pair holding a contact, so
// filtered and exact give the oracle's answers, conservative misses none.
TEST(Accuracy, ObbTreeInTheBoundedModesGivesTheOraclesAnswers) {
  for (const ExtremeScene& s : extreme_scenes()) {
    const bool truth = collides(s, kReferenceNarrow, Precision::Exact);
    EXPECT_EQ(collides(s, "obb-tree", Precision::Exact), truth) << s.name;
    EXPECT_EQ(collides(s, "obb-tree", Precision::Filtered), truth) << s.name;
    if (truth) {
      EXPECT_TRUE(collides(s, "obb-tree", Precision::Conservative)) << s.name;
    }
  }
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  for (int k = 0; k < 100; ++k)
    for (bool gap : {false, true}) {
      const Replay r = random_touching_pair(seed, k, gap);
      EXPECT_EQ(run_replay(r, config(kReferenceBroad, "obb-tree", Precision::Filtered)).frames,
                run_replay(r, config(kReferenceBroad, kReferenceNarrow, Precision::Exact)).frames)
          << "trial " << k << (gap ? " apart" : " touching");
    }
  // On a scene of larger meshes: the same pairs as all-triangles' oracle, from far fewer tests.
  const Replay scene = test::record(test::random_scene(seed, 60, 2, 1.5));
  const RunResult tree = run_replay(scene, config(kReferenceBroad, "obb-tree", Precision::Filtered));
  const RunResult all = run_replay(scene, config(kReferenceBroad, kReferenceNarrow, Precision::Filtered));
  EXPECT_EQ(tree.frames, all.frames);
  EXPECT_LT(tree.counters.triangle_tests * 5, all.counters.triangle_tests);
  EXPECT_EQ(run_replay(scene, config(kReferenceBroad, "obb-tree", Precision::Exact)).frames, all.frames);
}

TEST(Accuracy, ConservativeMakesOnlyFalsePositivesOnTheExtremeScenes) {
  for (const ExtremeScene& s : extreme_scenes()) {
    const bool truth = collides(s, kReferenceNarrow, Precision::Exact);
    if (truth) {
      EXPECT_TRUE(collides(s, kReferenceNarrow, Precision::Conservative)) << s.name;
    }
    // Clear gaps (2^-20 of the size and more, at the origin) stay gaps.
    if (s.name == "gap-2^-10" || s.name == "gap-2^-20") {
      EXPECT_FALSE(collides(s, kReferenceNarrow, Precision::Conservative)) << s.name;
    }
  }
}

// A strategy computes in exactly the precisions the registry lists for it and refuses the others.
TEST(Accuracy, EveryNarrowPhaseHasTheModesItLists) {
  const Precision all[] = {Precision::Float, Precision::Double, Precision::Exact, Precision::Conservative,
                           Precision::Filtered};
  for (const auto& n : narrow_strategies()) {
    if (!test::runs_here(n)) continue;
    for (Precision p : all) {
      StrategyOptions options;
      options.precision = p;
      if (std::find(n.precisions.begin(), n.precisions.end(), p) != n.precisions.end()) {
        EXPECT_NO_THROW(n.make(options)) << n.name << " " << to_string(p);
      } else {
        EXPECT_THROW(n.make(options), UnsupportedError) << n.name << " " << to_string(p);
      }
    }
  }
  for (const char* every : {"all-triangles", "obb-tree"}) EXPECT_EQ(find_narrow(every).precisions.size(), 5u) << every;
  EXPECT_EQ(parse_precision("exact"), Precision::Exact);
  EXPECT_EQ(to_string(Precision::Exact), "exact");
  EXPECT_FALSE(parse_precision("quad").has_value());
}

}  // namespace
}  // namespace collide

namespace collide {
namespace {

TEST(PrecisionAuto, ExtentOfAReplayTakesEveryFrame) {
  Replay r;
  r.geometry.meshes = {{{{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}}};  // edges 1, 1 and sqrt(2)
  r.geometry.object_mesh = {0, 0};
  const Mat3<double> identity = Mat3<double>::identity();
  r.poses = {make_similarity_pose(identity, 1, {0, 0, 0}), make_similarity_pose(identity, 2, {3, 0, 0}),
             make_similarity_pose(identity, 0.5, {0, -1000, 0}), make_similarity_pose(identity, 1, {5, 0, 0})};
  const SceneExtent e = extent_of(r);
  EXPECT_DOUBLE_EQ(e.offset, 1000);
  EXPECT_DOUBLE_EQ(e.smallest_feature, 0.5);  // the edge of 1 at scale 0.5, in frame 1
  EXPECT_NEAR(e.object_radius, 2 * std::sqrt(3.0), 1e-12);
}

TEST(PrecisionAuto, FloatForOrdinaryScenesMoreWhereTheToleranceIsTight) {
  const SceneExtent e{100, 1, 0.1};
  EXPECT_LT(decision_error_bound(Precision::Double, e), 1e-6 * decision_error_bound(Precision::Float, e));
  EXPECT_EQ(choose_precision(e, 1e-3, true).precision, Precision::Float);
  EXPECT_EQ(choose_precision(e, 1e-9, true).precision, Precision::Double);
  const PrecisionChoice exact = choose_precision(e, 1e-16, true);
  EXPECT_EQ(exact.precision, Precision::Filtered);
  EXPECT_NE(exact.why.find("both bounds exceed"), std::string::npos) << exact.why;
  const PrecisionChoice capped = choose_precision(e, 1e-16, false);
  EXPECT_EQ(capped.precision, Precision::Double);
  EXPECT_NE(capped.why.find("no filtered mode"), std::string::npos) << capped.why;
  // A scene of points alone has no size to scale a tolerance by.
  EXPECT_EQ(choose_precision(SceneExtent{1, 1}, 0.5, true).precision, Precision::Filtered);
  // Far from the origin double's share of the bound (the poses) grows, float's own does not.
  const SceneExtent far{1e12, 1, 0.1};
  EXPECT_GT(decision_error_bound(Precision::Double, far), 1e3 * decision_error_bound(Precision::Double, e));
}

// The bound is only useful if it holds: on every extreme scene with a gap, asking for a tolerance
// a quarter of that gap must give a precision that sees the gap as the oracle does.
TEST(PrecisionAuto, ThePickSeesEveryGapWiderThanTheTolerance) {
  std::size_t checked = 0, above_float = 0;
  for (const ExtremeScene& s : extreme_scenes()) {
    const std::size_t at = s.name.rfind("gap-2^");
    if (at == std::string::npos) continue;
    const int k = std::stoi(s.name.substr(at + 6));
    if (k < -40) continue;  // rotated copies round their gap by more than a quarter of it
    const SceneExtent extent = extent_of(s.replay);
    // Gaps are 2^k of the unit the cube's half side is; scaled cubes scale them along.
    const double gap = std::ldexp(1.0, k) * s.replay.poses[0].scale;
    const PrecisionChoice choice = choose_precision(extent, gap / 4 / extent.smallest_feature, true);
    const bool oracle = collides(s, kReferenceNarrow, Precision::Exact);
    EXPECT_EQ(collides(s, kReferenceNarrow, choice.precision), oracle) << s.name << ": " << choice.why;
    ++checked;
    above_float += choice.precision != Precision::Float;
  }
  EXPECT_GT(checked, 15u);
  EXPECT_GT(above_float, 3u);  // the tight gaps need more than float
}

}  // namespace
}  // namespace collide

namespace collide {
namespace {

bool collides_in(const ExtremeScene& s, Precision p, Frame frame) {
  PipelineConfig c = test::config(kReferenceBroad, kReferenceNarrow, p);
  c.options.frame = frame;
  return !run_replay(s.replay, c).frames[0].empty();
}

// What computing in one object's frame buys: far from the origin, float in world coordinates
// cannot hold a gap of 2^-10 (its spacing at 1e6 is 2^-4), while float in the first object's
// frame keeps every gap above its own resolution at the objects' size. Double in world
// coordinates computes on the oracle's own inputs: exact wherever the coordinates are.
TEST(Accuracy, ObjectFrameKeepsFarGapsThatFloatInWorldCoordinatesLoses) {
  for (const char* name : {"far-1e6-gap-2^-10", "far-1e9-gap-2^-10", "far-1e9-gap-2^-20"}) {
    const ExtremeScene& s = find_extreme_scene(name);
    ASSERT_EQ(s.collide, false) << name;
    EXPECT_TRUE(collides_in(s, Precision::Float, Frame::World)) << name << ": world-frame float held the gap";
  }
  for (const ExtremeScene& s : extreme_scenes()) {
    if (s.family == "rotated") continue;
    const bool truth = collides(s, kReferenceNarrow, Precision::Exact);
    if (s.family == "far" && !below_float_resolution(s)) {
      EXPECT_EQ(collides_in(s, Precision::Float, Frame::Object), truth) << s.name;
    }
    EXPECT_EQ(collides_in(s, Precision::Double, Frame::World), truth) << s.name;
  }
}

TEST(Accuracy, WorldFrameIsAllTrianglesFloatAndDoubleOnly) {
  const ExtremeScene& s = find_extreme_scene("gap-2^-10");
  PipelineConfig c = test::config(kReferenceBroad, "obb-tree");
  c.options.frame = Frame::World;
  EXPECT_THROW(run_replay(s.replay, c), UnsupportedError);
  c = test::config(kReferenceBroad, kReferenceNarrow, Precision::Conservative);
  c.options.frame = Frame::World;
  EXPECT_THROW(run_replay(s.replay, c), UnsupportedError);
}

}  // namespace
}  // namespace collide
