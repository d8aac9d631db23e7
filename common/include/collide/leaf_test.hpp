#pragma once
// The one leaf test every narrow phase shares, on host and device: triangles of B, moved into A's
// model frame, against triangles of A, stopping at the first contact. Only the walk that picks
// the leaves differs between strategies.
#include <cmath>
#include <cstdint>

#include "collide/tri_tri.hpp"

namespace collide {

/// A triangle's axis-aligned box, or a set of triangles'.
template <class T>
struct TriangleBox {
  Vec3<T> lo, hi;
  COLLIDE_HD_INLINE explicit TriangleBox(const Triangle<T>& t) : lo(t.v[0]), hi(t.v[0]) {
    add(t.v[1]);
    add(t.v[2]);
  }
  COLLIDE_HD_INLINE void add(Vec3<T> p) {
    lo = {std::fmin(lo.x, p.x), std::fmin(lo.y, p.y), std::fmin(lo.z, p.z)};
    hi = {std::fmax(hi.x, p.x), std::fmax(hi.y, p.y), std::fmax(hi.z, p.z)};
  }
  COLLIDE_HD_INLINE void add(const TriangleBox& b) {
    add(b.lo);
    add(b.hi);
  }
};

/// Whether two boxes are apart by more than `slack` on some axis. The coordinate axes are
/// separating directions like the SAT's, and comparing coordinates rounds nothing: a gap found
/// here is a gap between the triangles as given, so this rejection only ever removes a contact
/// that the rounding of the full test would have invented. A coordinate axis has unit 1-norm, so
/// the conservative mode's slack applies as it is. Most triangle pairs of a candidate pair fail
/// here, at a fraction of the cost of the full test's first axis.
template <class T>
COLLIDE_HD_INLINE bool boxes_apart(const TriangleBox<T>& a, const TriangleBox<T>& b, T slack) {
  return a.hi.x + slack < b.lo.x || b.hi.x + slack < a.lo.x || a.hi.y + slack < b.lo.y || b.hi.y + slack < a.lo.y ||
         a.hi.z + slack < b.lo.z || b.hi.z + slack < a.lo.z;
}

/// The full test of one triangle pair, b already in a's frame. A positive `slack` makes it the
/// conservative test (the SAT with that slack, whatever `test`).
template <class T>
COLLIDE_HD_INLINE bool full_triangle_contact(const Triangle<T>& a, const Triangle<T>& b_moved, TriTest test, T slack) {
  return slack > T(0) ? triangles_intersect_sat(a, b_moved, slack) : triangles_intersect(test, a, b_moved);
}

/// One triangle pair, b already in a's frame: their boxes, then the full test.
template <class T>
COLLIDE_HD_INLINE bool triangle_contact(const Triangle<T>& a, const Triangle<T>& b_moved, TriTest test, T slack) {
  return !boxes_apart(TriangleBox<T>(a), TriangleBox<T>(b_moved), slack) &&
         full_triangle_contact(a, b_moved, test, slack);
}

/// The box tests of first_contact_in_box, as a walk that stops at each triangle pair whose boxes
/// overlap: a's triangle `i` against `moved` (b's triangle `row - 1` in a's frame) is left to the
/// full test, so that a GPU warp can gather its lanes' full tests (every lane walks to its next
/// one, then those holding one test together). Each of b's triangles is moved and boxed once; one
/// whose box misses `a_all` settles its row at once. `tests` counts the triangle pairs settled,
/// however settled.
template <class T>
struct BoxedTriangleWalk {
  TriangleBox<T> a_all;
  const TriangleBox<T>* a_boxes;  ///< null: each of a's boxes computed where needed
  const Triangle<T>* a;
  const Triangle<T>* b;
  Affine<T> b_in_a;
  T slack;
  uint32_t a_count, b_count, row = 0, i;
  uint64_t tests = 0;
  Triangle<T> moved{};
  TriangleBox<T> moved_box{moved};

  COLLIDE_HD_INLINE BoxedTriangleWalk(const TriangleBox<T>& a_all_, const TriangleBox<T>* a_boxes_,
                                      const Triangle<T>* a_, uint32_t a_count_, const Triangle<T>* b_,
                                      uint32_t b_count_, const Affine<T>& b_in_a_, T slack_)
      : a_all(a_all_), a_boxes(a_boxes_), a(a_), b(b_), b_in_a(b_in_a_), slack(slack_), a_count(a_count_),
        b_count(b_count_), i(a_count_) {}

  /// Box tests up to the next triangle pair whose boxes overlap (true: a[i] against `moved`), or
  /// to the end of the walk (false).
  COLLIDE_HD_INLINE bool next_overlap() {
    for (;;) {
      if (i == a_count) {  // the row is done: the next one
        if (row == b_count) return false;
        moved = b_in_a.apply(b[row++]);
        moved_box = TriangleBox<T>(moved);
        if (boxes_apart(a_all, moved_box, slack)) tests += a_count;
        else i = 0;
        continue;
      }
      ++tests;
      if (!boxes_apart(a_boxes ? a_boxes[i] : TriangleBox<T>(a[i]), moved_box, slack)) return true;
      ++i;
    }
  }
  /// The full test of the pair next_overlap stopped at (`test` and the walk's slack).
  COLLIDE_HD_INLINE bool full_test(TriTest test) const { return full_triangle_contact(a[i], moved, test, slack); }
  /// Past the pair next_overlap stopped at, its full test having found no contact.
  COLLIDE_HD_INLINE void pass() { ++i; }
};

/// One row: a's triangles against `moved` (one of b's, in a's frame, boxed as `moved_box`) up to
/// the first contact; its index, or a_count where there is none. `a_boxes` null: each of a's boxes
/// computed here. Box tests up to the row's next overlap, then its full test: the same tests in
/// the same order as one loop over i; but where a GPU thread walks a row, its warp's lanes meet
/// their overlaps at different i, and in this form the lanes holding one run the full tests
/// together (the inner loop's end is where they reconverge), instead of the warp running, one
/// after another, a full test at every i where any lane's boxes overlap.
template <class T>
COLLIDE_HD_INLINE uint32_t first_contact_in_row(const TriangleBox<T>* a_boxes, const Triangle<T>* a, uint32_t a_count,
                                                const Triangle<T>& moved, const TriangleBox<T>& moved_box, TriTest test,
                                                T slack) {
  for (uint32_t i = 0; i < a_count; ++i) {
    while (i < a_count && boxes_apart(a_boxes ? a_boxes[i] : TriangleBox<T>(a[i]), moved_box, slack)) ++i;
    if (i == a_count) break;
    if (full_triangle_contact(a[i], moved, test, slack)) return i;
  }
  return a_count;
}

/// Every triangle pair in order until the first contact (triangle_contact's `slack`), `a_all`
/// being the box of all of a's triangles and `a_boxes` each one's (null: computed here, for a
/// tree's leaves of a few triangles; meshes keep theirs): BoxedTriangleWalk with each full test
/// made where the walk stops, written as loops over b's rows and a's triangles: the walk's form
/// was no faster on the CPU (docs/decisions/leaf-test-boxes.md). `triangle_tests` counts the
/// triangle pairs settled, however settled.
template <class T>
COLLIDE_HD bool first_contact_in_box(const TriangleBox<T>& a_all, const TriangleBox<T>* a_boxes, const Triangle<T>* a,
                                     uint32_t a_count, const Triangle<T>* b, uint32_t b_count, const Affine<T>& b_in_a,
                                     TriTest test, uint64_t& triangle_tests, T slack) {
  for (uint32_t j = 0; j < b_count; ++j) {
    const Triangle<T> moved = b_in_a.apply(b[j]);
    const TriangleBox<T> moved_box(moved);
    if (boxes_apart(a_all, moved_box, slack)) {
      triangle_tests += a_count;
      continue;
    }
    const uint32_t i = first_contact_in_row(a_boxes, a, a_count, moved, moved_box, test, slack);
    if (i < a_count) {
      triangle_tests += i + 1;
      return true;
    }
    triangle_tests += a_count;
  }
  return false;
}

/// What first_contact_in_box meets on one candidate, counted (`collide census`): every row and
/// every overlapping pair of triangle boxes, and the part of them its walk reaches before its
/// first contact. Figures for choosing a GPU layout (how many of a pair's rows survive a's box,
/// how many full tests a pair makes), which the GPU kernels cannot count without changing what
/// they time.
struct LeafCensus {
  uint64_t rows = 0;            ///< b's triangles
  uint64_t rows_kept = 0;       ///< of them, those whose box meets a's mesh box
  uint64_t box_overlaps = 0;    ///< triangle pairs whose boxes overlap, over every kept row
  uint64_t contacts = 0;        ///< of them, those in contact by the full test
  uint64_t walk_rows = 0;       ///< rows the walk moves into a's frame, up to its first contact
  uint64_t walk_rows_kept = 0;  ///< of them, those whose box meets a's mesh box
  uint64_t walk_box_tests = 0;  ///< tests of a's triangle boxes in the kept rows it walks
  uint64_t walk_full_tests = 0;
  bool contact = false;

  void add(const LeafCensus& o) {
    rows += o.rows;
    rows_kept += o.rows_kept;
    box_overlaps += o.box_overlaps;
    contacts += o.contacts;
    walk_rows += o.walk_rows;
    walk_rows_kept += o.walk_rows_kept;
    walk_box_tests += o.walk_box_tests;
    walk_full_tests += o.walk_full_tests;
  }
};

/// first_contact_in_box's arguments (`a_boxes` not null), every row and triangle pair visited:
/// the walk's counts are those of the same tests in the same order, up to where it would stop.
template <class T>
LeafCensus census_of_leaves(const TriangleBox<T>& a_all, const TriangleBox<T>* a_boxes, const Triangle<T>* a,
                            uint32_t a_count, const Triangle<T>* b, uint32_t b_count, const Affine<T>& b_in_a,
                            TriTest test, T slack) {
  LeafCensus c;
  c.rows = b_count;
  for (uint32_t j = 0; j < b_count; ++j) {
    const bool walking = !c.contact;
    const Triangle<T> moved = b_in_a.apply(b[j]);
    const TriangleBox<T> moved_box(moved);
    c.walk_rows += walking;
    if (boxes_apart(a_all, moved_box, slack)) continue;
    ++c.rows_kept;
    c.walk_rows_kept += walking;
    for (uint32_t i = 0; i < a_count; ++i) {
      const bool walks_here = !c.contact;
      c.walk_box_tests += walks_here;
      if (boxes_apart(a_boxes[i], moved_box, slack)) continue;
      ++c.box_overlaps;
      c.walk_full_tests += walks_here;
      if (!full_triangle_contact(a[i], moved, test, slack)) continue;
      ++c.contacts;
      c.contact = true;
    }
  }
  return c;
}

/// The box of triangles [0, count), count > 0.
template <class T>
COLLIDE_HD_INLINE TriangleBox<T> box_of(const Triangle<T>* t, uint32_t count) {
  TriangleBox<T> box(t[0]);
  for (uint32_t i = 1; i < count; ++i) box.add(TriangleBox<T>(t[i]));
  return box;
}

/// first_contact_in_box, every box computed here (a tree's leaves: a few triangles).
template <class T>
COLLIDE_HD bool first_contact(const Triangle<T>* a, uint32_t a_count, const Triangle<T>* b, uint32_t b_count,
                              const Affine<T>& b_in_a, TriTest test, uint64_t& triangle_tests, T slack = T(0)) {
  if (a_count == 0) return false;
  return first_contact_in_box(box_of(a, a_count), static_cast<const TriangleBox<T>*>(nullptr), a, a_count, b, b_count,
                              b_in_a, test, triangle_tests, slack);
}

}  // namespace collide
