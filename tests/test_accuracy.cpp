// Speed against accuracy: the exact oracle against the scenes whose answer is known by
// construction, and float and double against the oracle within what the README documents for
// them. The GPU narrow phases are held to the CPU's answers at the same precision in
// test_gpu_narrow.cpp.
#include <gtest/gtest.h>

#include <set>

#include "collide/error.hpp"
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

TEST(Accuracy, ExactModeIsTheCpuAllTrianglesOnly) {
  StrategyOptions exact;
  exact.precision = Precision::Exact;
  EXPECT_NO_THROW(find_narrow(kReferenceNarrow).make(exact));
  try {
    find_narrow("obb-tree").make(exact);
    ADD_FAILURE() << "obb-tree accepted precision exact";
  } catch (const UnsupportedError& e) {
    EXPECT_NE(std::string(e.what()).find("all-triangles"), std::string::npos) << e.what();
  }
  for (const auto& n : narrow_strategies())
    if (n.device == Device::Gpu && device_available(Device::Gpu)) {
      EXPECT_THROW(n.make(exact), UnsupportedError) << n.name;
    }
  EXPECT_EQ(parse_precision("exact"), Precision::Exact);
  EXPECT_EQ(to_string(Precision::Exact), "exact");
  EXPECT_FALSE(parse_precision("quad").has_value());
}

}  // namespace
}  // namespace collide
