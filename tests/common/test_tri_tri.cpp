// Triangle-triangle tests on enumerated cases (as CGAL's tests do): every case in both argument
// orders, all vertex orders, both tests and both precisions; then the two independent tests
// against each other on random triangles; then the narrow phases' leaf test (their boxes first) on
// the same cases, gaps against slacks, and kept boxes against computed ones.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "collide/exact.hpp"
#include "collide/leaf_test.hpp"
#include "collide/random.hpp"
#include "collide/tri_tri.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using T3 = Triangle<double>;

struct Case {
  const char* name;
  T3 a, b;
  bool intersect;
};

// Coordinates are small integers and halves, so both precisions compute every case exactly and
// touching stays touching.
const Case kCases[] = {
    {"separated, parallel planes", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{0, 0, 1}, {1, 0, 1}, {0, 1, 1}}}, false},
    {"separated, skew", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{2, 2, -1}, {2, 2, 1}, {3, 3, 0}}}, false},
    {"crossing through the interior",
     {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}},
     {{{1, 1, -1}, {1, 1, 1}, {2, 0.5, 0.5}}},
     true},
    {"crossing edge through edge",
     {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}},
     {{{-1, 0.5, -1}, {3, 0.5, -1}, {1, 0.5, 1}}},
     true},
    {"vertex touching the face", {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}}, {{{1, 1, 0}, {1, 1, 2}, {2, 1, 2}}}, true},
    {"vertex touching a vertex", {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}, {{{0, 0, 0}, {-1, 0, 1}, {0, -1, 1}}}, true},
    {"vertex just off a vertex", {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}, {{{0, 0, 0.5}, {-1, 0, 1}, {0, -1, 1}}}, false},
    {"edge touching an edge", {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}, {{{1, -1, 0}, {1, 1, 0}, {1, 0, 2}}}, true},
    {"edge lying on the face", {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}}, {{{1, 1, 0}, {2, 1, 0}, {1.5, 1, 2}}}, true},
    {"edges crossing at a point, planes apart",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, -2}}},
     {{{1, -1, 0}, {1, 1, 0}, {1, 0, 2}}},
     true},
    {"face on face, overlapping",
     {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}},
     {{{0.5, 0.5, 0}, {3, 0.5, 0}, {0.5, 3, 0}}},
     true},
    {"coplanar, separated", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{1, 1, 0}, {2, 1, 0}, {1, 2, 0}}}, false},
    {"coplanar, sharing an edge", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{1, 0, 0}, {0, 1, 0}, {1, 1, 0}}}, true},
    {"coplanar, touching at a vertex", {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}}, {{{1, 0, 0}, {2, 0, 0}, {2, 1, 0}}}, true},
    {"coplanar, vertex on an edge", {{{0, 0, 0}, {2, 0, 0}, {0, 2, 0}}}, {{{1, 1, 0}, {2, 2, 0}, {3, 1, 0}}}, true},
    {"coplanar, one inside the other", {{{0, 0, 0}, {8, 0, 0}, {0, 8, 0}}}, {{{1, 1, 0}, {2, 1, 0}, {1, 2, 0}}}, true},
    {"coplanar, collinear edges apart",
     {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
     {{{2, 0, 0}, {3, 0, 0}, {2, -1, 0}}},
     false},
    {"degenerate: segment piercing the face",
     {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}},
     {{{1, 1, -1}, {1, 1, 1}, {1, 1, 0}}},
     true},
    {"degenerate: coplanar segment passing a corner",
     {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
     {{{0.5, -1, 0}, {2.5, 1, 0}, {1.5, 0, 0}}},
     false},
    {"degenerate: coplanar segment through a corner",
     {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
     {{{0, -1, 0}, {2, 1, 0}, {1, 0, 0}}},
     true},
    {"degenerate: point on the face", {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}}, {{{1, 1, 0}, {1, 1, 0}, {1, 1, 0}}}, true},
    {"degenerate: point above the face",
     {{{0, 0, 0}, {4, 0, 0}, {0, 4, 0}}},
     {{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}},
     false},
    {"degenerate: point beside the triangle in its plane",
     {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}},
     {{{1, 1, 0}, {1, 1, 0}, {1, 1, 0}}},
     false},
    {"degenerate: segments crossing", {{{0, 0, 0}, {2, 2, 0}, {1, 1, 0}}}, {{{0, 2, 0}, {2, 0, 0}, {1, 1, 0}}}, true},
    {"degenerate: segments skew", {{{0, 0, 0}, {2, 2, 0}, {1, 1, 0}}}, {{{0, 2, 1}, {2, 0, 1}, {1, 1, 1}}}, false},
    {"degenerate: coplanar segments apart",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}},
     {{{0, 1, 0}, {1, 3, 0}, {0.5, 2, 0}}},
     false},
    {"degenerate: parallel segments apart",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}},
     {{{0, 1, 0}, {2, 1, 0}, {1, 1, 0}}},
     false},
    {"degenerate: collinear segments overlapping",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}},
     {{{1, 0, 0}, {3, 0, 0}, {2, 0, 0}}},
     true},
    {"degenerate: collinear segments apart",
     {{{0, 0, 0}, {1, 0, 0}, {0.5, 0, 0}}},
     {{{2, 0, 0}, {3, 0, 0}, {2.5, 0, 0}}},
     false},
    {"degenerate: point on a segment",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}},
     {{{0.5, 0, 0}, {0.5, 0, 0}, {0.5, 0, 0}}},
     true},
    {"degenerate: point off a segment",
     {{{0, 0, 0}, {2, 0, 0}, {1, 0, 0}}},
     {{{0.5, 0.5, 0}, {0.5, 0.5, 0}, {0.5, 0.5, 0}}},
     false},
    {"degenerate: equal points", {{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}}, {{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}}, true},
    {"degenerate: distinct points", {{{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}}, {{{1, 1, 2}, {1, 1, 2}, {1, 1, 2}}}, false},
};

template <class T>
Triangle<T> permuted(const T3& t, const std::array<int, 3>& order) {
  return cast<T>(T3{{t.v[order[0]], t.v[order[1]], t.v[order[2]]}});
}

// A triangle of uniform coordinates in [0, scale), from counters first .. first + 8 of the stream.
T3 random_triangle(uint64_t seed, uint64_t stream, uint64_t first, double scale = 1.0) {
  T3 t;
  for (int v = 0; v < 3; ++v)
    for (int c = 0; c < 3; ++c) t.v[v][c] = scale * uniform(seed, stream, first + 3 * v + c);
  return t;
}

template <class T>
void check_every_order(const Case& c, TriTest test) {
  std::array<int, 3> pa{0, 1, 2};
  do {
    std::array<int, 3> pb{0, 1, 2};
    do {
      const Triangle<T> a = permuted<T>(c.a, pa), b = permuted<T>(c.b, pb);
      ASSERT_EQ(triangles_intersect(test, a, b), c.intersect)
          << c.name << " (a, b), vertex orders " << pa[0] << pa[1] << pa[2] << " / " << pb[0] << pb[1] << pb[2];
      ASSERT_EQ(triangles_intersect(test, b, a), c.intersect)
          << c.name << " (b, a), vertex orders " << pa[0] << pa[1] << pa[2] << " / " << pb[0] << pb[1] << pb[2];
    } while (std::next_permutation(pb.begin(), pb.end()));
  } while (std::next_permutation(pa.begin(), pa.end()));
}

class KnownCases : public ::testing::TestWithParam<TriTest> {};

TEST_P(KnownCases, EveryOrderEveryPrecision) {
  for (const Case& c : kCases) {
    check_every_order<double>(c, GetParam());
    check_every_order<float>(c, GetParam());
  }
}

INSTANTIATE_TEST_SUITE_P(Tests, KnownCases, ::testing::Values(TriTest::Sat, TriTest::Moller),
                         [](const auto& info) { return info.param == TriTest::Sat ? "Sat" : "Moller"; });

TEST(TriTri, ExactOracleGivesTheKnownAnswers) {
  for (const Case& c : kCases) {
    std::array<int, 3> pa{0, 1, 2};
    do {
      std::array<int, 3> pb{0, 1, 2};
      do {
        const T3 a = permuted<double>(c.a, pa), b = permuted<double>(c.b, pb);
        ASSERT_EQ(exact_triangles_intersect(a, b), c.intersect) << c.name << " (a, b)";
        ASSERT_EQ(exact_triangles_intersect(b, a), c.intersect) << c.name << " (b, a)";
      } while (std::next_permutation(pb.begin(), pb.end()));
    } while (std::next_permutation(pa.begin(), pa.end()));
  }
}

TEST(TriTri, ExactOracleAgreesWithSeparatingAxesOnRandomTriangles) {
  // Random coordinates almost never come within rounding of touching, so the two must agree.
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  int hits = 0;
  const int trials = 20000;
  for (int k = 0; k < trials; ++k) {
    const T3 a = random_triangle(seed, k, 0), b = random_triangle(seed, k, 9);
    const bool exact = exact_triangles_intersect(a, b);
    ASSERT_EQ(exact, triangles_intersect_sat(a, b)) << "trial " << k;
    hits += exact;
  }
  EXPECT_GT(hits, trials / 10);
  EXPECT_LT(hits, trials * 9 / 10);
}

TEST(TriTri, TranslatedCasesKeepTheirAnswer) {
  // A shift by a power of two keeps the coordinates exact, so the answers must not change.
  const Vec3<double> shift{1024, -512, 256};
  for (const Case& c : kCases) {
    T3 a = c.a, b = c.b;
    for (auto& v : a.v) v = v + shift;
    for (auto& v : b.v) v = v + shift;
    EXPECT_EQ(triangles_intersect_sat(a, b), c.intersect) << c.name;
    EXPECT_EQ(triangles_intersect_moller(a, b), c.intersect) << c.name;
  }
}

TEST(TriTri, SeparatingAxesAndIntervalsAgreeOnRandomTriangles) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  int hits = 0;
  const int trials = 200000;
  for (int k = 0; k < trials; ++k) {
    const T3 a = random_triangle(seed, k, 0), b = random_triangle(seed, k, 9);
    const bool sat = triangles_intersect_sat(a, b);
    ASSERT_EQ(sat, triangles_intersect_moller(a, b)) << "trial " << k;
    hits += sat;
  }
  // Neither answer may dominate, or the comparison would prove little.
  EXPECT_GT(hits, trials / 10);
  EXPECT_LT(hits, trials * 9 / 10);
}

// The leaf test every narrow phase runs (boxes, then the full test) keeps every known answer:
// the boxes of touching triangles touch, and closed boxes that touch are not apart.
TEST(LeafTest, BoxesKeepEveryKnownAnswer) {
  for (const Case& c : kCases)
    for (TriTest test : {TriTest::Sat, TriTest::Moller}) {
      std::array<int, 3> order{0, 1, 2};
      do {
        const Triangle<double> a = permuted<double>(c.a, order), b = permuted<double>(c.b, {0, 1, 2});
        EXPECT_EQ(triangle_contact(a, b, test, 0.0), c.intersect) << c.name;
        EXPECT_EQ(triangle_contact(b, a, test, 0.0), c.intersect) << c.name;
        const Triangle<float> af = cast<float>(a), bf = cast<float>(b);
        EXPECT_EQ(triangle_contact(af, bf, test, 0.0f), c.intersect) << c.name << " (float)";
      } while (std::next_permutation(order.begin(), order.end()));
    }
}

// Only a gap wider than the slack proves boxes apart, on every axis and either side.
TEST(LeafTest, BoxesApartOnlyByMoreThanTheSlack) {
  const T3 unit{{{0, 0, 0}, {1, 0, 0}, {0, 1, 1}}};
  for (int axis = 0; axis < 3; ++axis)
    for (double side : {1.0, -1.0})
      for (double gap : {0.0, std::ldexp(1.0, -40), 0.25}) {  // exact in binary, so the gap is the gap
        T3 moved = unit;
        for (auto& v : moved.v) v[axis] += side * (1 + gap);  // the unit box spans [0, 1] on every axis
        const TriangleBox<double> a(unit), b(moved);
        EXPECT_EQ(boxes_apart(a, b, 0.0), gap > 0) << axis << " " << side << " " << gap;
        EXPECT_FALSE(boxes_apart(a, b, gap)) << "a slack as wide as the gap keeps them: " << axis << " " << gap;
        EXPECT_EQ(boxes_apart(a, b, gap / 2), gap > 0) << axis << " " << side << " " << gap;
      }
}

/// Twelve triangles of a and twelve smaller ones of b, b turned about z and moved by up to 1:
/// about half of such pairs of meshes touch somewhere.
struct RandomLeaves {
  std::vector<T3> a, b;
  Affine<double> b_in_a;
  std::vector<TriangleBox<double>> boxes;  ///< a's
  RandomLeaves(uint64_t seed, uint64_t k) {
    for (uint64_t t = 0; t < 12; ++t) {
      a.push_back(random_triangle(seed, k, 100 * t));
      b.push_back(random_triangle(seed, k, 5000 + 100 * t, 0.3));
    }
    const double angle = 6.283185307179586 * uniform(seed, k, 9999);
    b_in_a = {{{{std::cos(angle), -std::sin(angle), 0}, {std::sin(angle), std::cos(angle), 0}, {0, 0, 1}}},
              {uniform(seed, k, 9998), uniform(seed, k, 9997), 0.2}};
    for (const T3& t : a) boxes.emplace_back(t);
  }
};

// first_contact_in_box with each triangle's box kept gives first_contact's answer and count, the
// count of the row-by-row loop it stands for, and on random triangles (never within rounding of
// touching) the answer of the full test alone; BoxedTriangleWalk (the batched GPU layout's) gives
// the same answers and counts.
TEST(LeafTest, KeptBoxesGiveTheSameAnswersAndCounts) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  int contacts = 0;
  const int trials = 400;
  for (int k = 0; k < trials; ++k) {
    const auto& [a, b, b_in_a, boxes] = RandomLeaves(seed, k);
    uint64_t computed = 0, kept = 0;
    const bool with_computed = first_contact(a.data(), 12, b.data(), 12, b_in_a, TriTest::Sat, computed);
    const bool with_kept = first_contact_in_box(box_of(a.data(), 12), boxes.data(), a.data(), 12, b.data(), 12, b_in_a,
                                                TriTest::Sat, kept, 0.0);
    bool full_alone = false;
    for (const T3& bt : b)
      for (const T3& at : a) full_alone = full_alone || triangles_intersect_sat(at, b_in_a.apply(bt));
    // The walk's count, spelled out: row by row, a row whose box misses a's settled whole, else
    // pair by pair up to the first contact.
    uint64_t spelled = 0;
    bool spelled_contact = false;
    for (std::size_t j = 0; j < b.size() && !spelled_contact; ++j) {
      const T3 moved = b_in_a.apply(b[j]);
      if (boxes_apart(box_of(a.data(), 12), TriangleBox<double>(moved), 0.0)) {
        spelled += a.size();
        continue;
      }
      for (std::size_t i = 0; i < a.size() && !spelled_contact; ++i) {
        ++spelled;
        spelled_contact = triangle_contact(a[i], moved, TriTest::Sat, 0.0);
      }
    }
    ASSERT_EQ(with_kept, spelled_contact) << "trial " << k;
    ASSERT_EQ(kept, spelled) << "trial " << k;
    // The walk the GPU's batched layout takes, its full tests made where it stops: the same.
    const TriangleBox<double>* kept_boxes = boxes.data();
    for (const TriangleBox<double>* a_boxes : {kept_boxes, static_cast<const TriangleBox<double>*>(nullptr)}) {
      BoxedTriangleWalk<double> walk(box_of(a.data(), 12), a_boxes, a.data(), 12, b.data(), 12, b_in_a, 0.0);
      bool walked_contact = false;
      while (!walked_contact && walk.next_overlap()) {
        walked_contact = walk.full_test(TriTest::Sat);
        if (!walked_contact) walk.pass();
      }
      ASSERT_EQ(walked_contact, with_kept) << "trial " << k;
      ASSERT_EQ(walk.tests, kept) << "trial " << k;
    }
    ASSERT_EQ(with_kept, with_computed) << "trial " << k;
    ASSERT_EQ(kept, computed) << "trial " << k;
    ASSERT_EQ(with_kept, full_alone) << "trial " << k;
    contacts += with_kept;
  }
  EXPECT_GT(contacts, trials / 10);
  EXPECT_LT(contacts, trials * 9 / 10);
}

// census_of_leaves (collide census) counts the walk of first_contact_in_box as that walk goes, and
// every row and box overlap besides: its counts against the walk's own count and the loops spelled
// out, on random triangles (about half the trials in contact).
TEST(LeafTest, CensusCountsWhatTheWalkMeets) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  int contacts = 0, cut_short = 0;
  for (int k = 0; k < 400; ++k) {
    const auto& [a, b, b_in_a, boxes] = RandomLeaves(seed, k);
    const TriangleBox<double> a_all = box_of(a.data(), 12);
    uint64_t walk_tests = 0;
    const bool walk_contact = first_contact_in_box(a_all, boxes.data(), a.data(), 12, b.data(), 12, b_in_a,
                                                   TriTest::Sat, walk_tests, 0.0);
    const LeafCensus c = census_of_leaves(a_all, boxes.data(), a.data(), 12, b.data(), 12, b_in_a, TriTest::Sat, 0.0);
    // Every row and pair, spelled out.
    uint64_t rows_kept = 0, overlaps = 0, touching = 0;
    for (const T3& bt : b) {
      const T3 moved = b_in_a.apply(bt);
      if (boxes_apart(a_all, TriangleBox<double>(moved), 0.0)) continue;
      ++rows_kept;
      for (const T3& at : a) {
        if (boxes_apart(TriangleBox<double>(at), TriangleBox<double>(moved), 0.0)) continue;
        ++overlaps;
        touching += triangles_intersect_sat(at, moved);
      }
    }
    ASSERT_EQ(c.contact, walk_contact) << "trial " << k;
    ASSERT_EQ(c.rows, 12u);
    ASSERT_EQ(c.rows_kept, rows_kept) << "trial " << k;
    ASSERT_EQ(c.box_overlaps, overlaps) << "trial " << k;
    ASSERT_EQ(c.contacts, touching) << "trial " << k;
    ASSERT_EQ(c.contact, touching > 0) << "trial " << k;
    // The walk's count settles a missed row whole and tests a kept row's boxes one by one.
    ASSERT_EQ(walk_tests, (c.walk_rows - c.walk_rows_kept) * 12 + c.walk_box_tests) << "trial " << k;
    ASSERT_LE(c.walk_full_tests, c.walk_box_tests) << "trial " << k;
    ASSERT_LE(c.walk_full_tests, c.box_overlaps) << "trial " << k;
    ASSERT_LE(c.walk_rows_kept, c.rows_kept) << "trial " << k;
    if (!c.contact) {  // without a contact the walk goes everywhere
      ASSERT_EQ(c.walk_rows, c.rows) << "trial " << k;
      ASSERT_EQ(c.walk_rows_kept, c.rows_kept) << "trial " << k;
      ASSERT_EQ(c.walk_box_tests, c.rows_kept * 12) << "trial " << k;
      ASSERT_EQ(c.walk_full_tests, c.box_overlaps) << "trial " << k;
    }
    contacts += c.contact;
    cut_short += c.walk_full_tests < c.box_overlaps;
  }
  EXPECT_GT(contacts, 40);
  EXPECT_GT(cut_short, 20) << "the walk's early exit was met too rarely to be tested";
}

}  // namespace
}  // namespace collide
