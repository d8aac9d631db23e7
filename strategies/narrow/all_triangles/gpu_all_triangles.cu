// narrow `gpu-all-triangles`: every triangle pair of each candidate (the same boxes and tests as
// the CPU's all-triangles, first_contact_in_box), for the earlier CUDA port's small meshes of 8 and 24
// triangles, where a tree walk costs more than it saves. Any invertible pose. Six layouts
// (`--triangle-layout`, TriangleLayout): a warp a pair sharing out its full tests (spread), auto's for frames too small
// to fill the card; a warp dealing out the rows and full tests of its 32 pairs (pooled), auto's
// for the others; a warp a pair (warp); a thread a pair whose lanes gather their full tests
// across rows (batched); a plain thread a pair; and the triangle pairs whose boxes overlap listed
// by a thread a pair, then one full test a thread. The warp, batched, pooled and spread kernels
// also come capped at 128 registers (`--register-cap`), all but batched by default
// (AllTrianglesPolicy). A plain thread a pair leaves lanes idle (a full test that one lane of 32
// needs holds the others), which batching cuts, and pooling more; listing boxes every triangle
// pair twice and gives up the early exit (docs/decisions/triangle-layouts.md).
//
// Precisions: float and double; `conservative` is double with the CPU's error bound (the same
// slack from the same double arithmetic, so the same answers); `filtered` and `exact` run the
// conservative test here in float (with float's bound) and hand only the pairs it could not prove
// apart to the CPU's filtered all-triangles (float, double, then exact predicates on the host), so
// their answers are the oracle's. `--frame world`
// (float and double) moves both triangles into world coordinates in double, then rounds them, as
// the CPU's all-triangles does in that frame.
#include <algorithm>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "strategies/gpu_strategies.hpp"
#include "strategies/narrow/all_triangles/leaf_meshes.hpp"
#include "strategies/narrow/gpu_narrow_phase.cuh"

namespace collide {
namespace {

using gpu::NarrowFrame;

/// How a frame's triangle pairs spread over threads. Warp: a warp a pair, lanes over b's triangles.
/// Thread: a thread a pair, every triangle pair in turn up to the first contact. Batched: a thread
/// a pair whose lanes run their box tests until each holds a triangle pair for the full test, then
/// run those full tests together. Pooled: a warp takes 32 pairs, each lane boxes its own pair's
/// rows in step with the others, then the warp deals out the surviving rows of all 32 a row a lane
/// and the triangle pairs whose boxes overlap a full test a lane. Listed: a thread a pair lists the
/// triangle pairs whose boxes overlap, then one full test a thread. Spread: a warp a pair, each lane
/// boxing a row of b's triangles against a's, then the triangle pairs whose boxes overlap shared out
/// a full test a lane. Auto: AllTrianglesPolicy's choice by the frame's size.
enum class TriangleLayout { Auto, Warp, Thread, Batched, Pooled, Listed, Spread };
constexpr std::pair<TriangleLayout, const char*> kLayoutNames[] = {
    {TriangleLayout::Auto, "auto"},       {TriangleLayout::Warp, "warp"},     {TriangleLayout::Thread, "thread"},
    {TriangleLayout::Batched, "batched"}, {TriangleLayout::Pooled, "pooled"}, {TriangleLayout::Listed, "listed"},
    {TriangleLayout::Spread, "spread"}};

/// gpu-all-triangles' tuning (docs/decisions/triangle-layouts.md, register-cap.md).
struct AllTrianglesPolicy {
  /// Auto: spread while a warp a candidate takes at most this many times the threads the card
  /// holds at once (a thread a pair would leave it idle), else pooled.
  std::size_t spread_within_resident_times = 4;
  /// The one register cap compiled besides the compiler's choice: twice the resident warps in
  /// double, spilling the rest.
  int capped_registers = 128;
  /// The layouts compiled capped as well; `--register-cap auto` caps all of them but batched,
  /// whose spills cost more than its warps gain.
  TriangleLayout compiled_capped[4] = {TriangleLayout::Warp, TriangleLayout::Batched, TriangleLayout::Pooled,
                                       TriangleLayout::Spread};
  TriangleLayout uncapped_by_default = TriangleLayout::Batched;
  /// Listed: the list's first capacity, in triangle pairs a candidate (`--triangle-work-capacity 0`).
  std::size_t listed_per_candidate = 8;
};
constexpr AllTrianglesPolicy kPolicy{};
constexpr int kCappedRegisters = kPolicy.capped_registers;

const char* name_of(TriangleLayout layout) {
  for (const auto& [l, name] : kLayoutNames)
    if (l == layout) return name;
  return "auto";
}

/// gpu-all-triangles' own options, resolved.
struct AllTrianglesOptions {
  TriangleLayout layout = TriangleLayout::Auto;
  int register_cap = -1;  ///< 0 or kCappedRegisters; -1: auto
  std::size_t work_capacity = 0;
};

// A layout's kernel as the compiler allocates it, and capped (`name_capped`): two entry points on
// one body, since __maxnreg__(255) is not the same as no attribute (ptxas then allocates
// differently: float's warp layout took 136 registers instead of 124).
#define COLLIDE_LAYOUT_KERNELS(name)                                                                                  \
  template <class T>                                                                                                  \
  __global__ void name(NarrowFrame f, DeviceMeshes<T> m, TriTest test, gpu::PairSink hits, gpu::NarrowTally* tally) { \
    name##_body<T>(f, m, test, hits, tally);                                                                          \
  }                                                                                                                   \
  template <class T>                                                                                                  \
  __global__ void __maxnreg__(kCappedRegisters)                                                                       \
      name##_capped(NarrowFrame f, DeviceMeshes<T> m, TriTest test, gpu::PairSink hits, gpu::NarrowTally* tally) {    \
    name##_body<T>(f, m, test, hits, tally);                                                                          \
  }

/// The meshes on the device, as every layout reads them: triangles and their boxes in mesh order,
/// each mesh's box, first triangle and triangle count.
template <class T>
struct DeviceMeshes {
  const Triangle<T>* triangles;
  const TriangleBox<T>* mesh_box;
  const TriangleBox<T>* triangle_box;
  const uint32_t* first;
  const uint32_t* count;
};

/// What every layout starts a candidate with: where its meshes' triangles are (indices, which a
/// warp shuffles more cheaply than pointers) and b's triangles' frame in a's, with the pair's slack.
template <class T>
struct CandidateMeshes {
  uint32_t a_mesh, a_first, a_count, b_first, b_count;
  Affine<T> b_in_a;
  T slack;
};

template <class T>
__device__ __forceinline__ CandidateMeshes<T> candidate_meshes(const NarrowFrame& f, const DeviceMeshes<T>& m, Pair p) {
  const uint32_t ma = f.object_mesh[p.i], mb = f.object_mesh[p.j];
  return {ma,
          m.first[ma],
          m.count[ma],
          m.first[mb],
          m.count[mb],
          cast<T>(gpu::pair_relative_affine(f, p)),
          T(gpu::pair_triangle_slack<T>(f, p))};
}

template <class T>
__global__ void every_triangle(NarrowFrame f, DeviceMeshes<T> m, TriTest test, gpu::PairSink hits,
                               gpu::NarrowTally* tally) {
  gpu::ThreadWork work;
  gpu::for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    const CandidateMeshes<T> c = candidate_meshes(f, m, p);
    uint64_t tests = 0;
    if (first_contact_in_box(m.mesh_box[c.a_mesh], m.triangle_box + c.a_first, m.triangles + c.a_first, c.a_count,
                             m.triangles + c.b_first, c.b_count, c.b_in_a, test, tests, c.slack))
      hits.push(p);
    work.add(0, tests, true);
  });
  work.tally(tally);
}

/// A thread a pair, its full tests gathered across the warp: each lane walks its pair's boxes
/// (BoxedTriangleWalk: first_contact_in_box's box tests, in its order) until it holds a triangle
/// pair whose boxes overlap or its pair is done, and only then do the lanes holding one run the
/// full test, together. every_triangle gathers its lanes' full tests only within a row, its lanes
/// walking b's rows in step (first_contact_in_box); here each lane walks on across rows, so a
/// round gathers full tests from different rows, at the price of lanes moving b's triangles at
/// different times. A lane whose pair is done takes the next of a grid-stride loop over as many
/// threads as the card holds, so lanes stay busy until the candidates run out. The same tests in
/// the same order as every_triangle, so the same answers and counts (the CPU tests hold the walk
/// to first_contact_in_box).
template <class T>
__device__ __forceinline__ void every_triangle_batched_body(NarrowFrame f, DeviceMeshes<T> m, TriTest test,
                                                            gpu::PairSink hits, gpu::NarrowTally* tally) {
  const uint32_t n = f.candidates(), stride = gridDim.x * blockDim.x;
  gpu::ThreadWork work;
  auto walk_of = [&](Pair p) {
    const CandidateMeshes<T> c = candidate_meshes(f, m, p);
    return BoxedTriangleWalk<T>(m.mesh_box[c.a_mesh], m.triangle_box + c.a_first, m.triangles + c.a_first, c.a_count,
                                m.triangles + c.b_first, c.b_count, c.b_in_a, c.slack);
  };
  uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) {
    work.tally(tally);
    return;
  }
  Pair p = f.pairs[k];
  BoxedTriangleWalk<T> walk = walk_of(p);
  for (;;) {
    // Every lane walks its boxes to its next full test (or its pair's end); then those holding
    // one run it together.
    const bool held = walk.next_overlap();
    const bool contact = held && walk.full_test(test);
    if (held && !contact) {
      walk.pass();
      continue;
    }
    if (contact) hits.push(p);
    work.add(0, walk.tests, true);
    k += stride;
    if (k >= n) break;
    p = f.pairs[k];
    walk = walk_of(p);
  }
  work.tally(tally);
}
COLLIDE_LAYOUT_KERNELS(every_triangle_batched)

/// The n-th (from 0) set bit of `mask`, which has more than n.
__device__ __forceinline__ uint32_t nth_set_bit(uint64_t mask, uint32_t n) {
  for (uint32_t k = 0; k < n; ++k) mask &= mask - 1;
  return uint32_t(__ffsll((long long)mask) - 1);
}

/// The set bits of every lane's mask, numbered across the warp in lane order (lane l's from the
/// count of the lanes before it), so that the warp can share them out an item a lane. Every lane
/// of a full warp makes it and asks it.
class WarpBits {
 public:
  __device__ explicit WarpBits(uint64_t mask) : mask_(mask) {
    const uint32_t lane = threadIdx.x & 31, count = __popcll(mask);
    through_ = count;  // inclusive prefix sum over the lanes
    for (uint32_t d = 1; d < 32; d <<= 1) {
      const uint32_t other = __shfl_up_sync(kAll, through_, d);
      if (lane >= d) through_ += other;
    }
    total_ = __shfl_sync(kAll, through_, 31);
    before_ = through_ - count;
  }
  __device__ uint32_t total() const { return total_; }

  /// Where item (below total(), or any value on a lane with nothing to take) lies: its lane, the
  /// first whose inclusive sum passes it, and its rank among that lane's bits.
  struct Item {
    uint32_t lane, rank;
    uint64_t mask;  ///< the lane's
    __device__ uint32_t bit() const { return nth_set_bit(mask, rank); }
  };
  __device__ Item find(uint32_t item) const {
    uint32_t owner = 0;
    for (uint32_t step = 16; step; step >>= 1)
      if (__shfl_sync(kAll, through_, owner + step - 1) <= item) owner += step;
    return {owner, item - __shfl_sync(kAll, before_, owner), __shfl_sync(kAll, mask_, owner)};
  }

 private:
  static constexpr unsigned kAll = 0xffffffffu;
  uint64_t mask_;
  uint32_t through_, before_, total_;
};

/// A warp pools the work of its 32 pairs, so that its lanes run each kind of work together. On
/// brownian-slow at 64K x 24 (`collide census`), a pair's walk moves 17.5 of b's triangles
/// (rows), of which 15.5 miss a's box, and makes 44 box tests and 6 full tests of a's triangles:
/// a thread a pair (batched) runs the moves, box tests and full tests of its lanes at different
/// times, each with the few lanes that need it.
/// Here each lane first moves and boxes every row of its own pair against a's box, in step with
/// the other lanes. The surviving rows of all 32 pairs are then dealt 32 at a time, a row a lane,
/// whoever's pair it is (the pair's frame comes by shuffles): every pair's first surviving row,
/// then every pair's second and so on, so that a contact in an early row settles its pair before
/// its later rows are dealt. Each lane boxes its row against 64 of a's triangles at a time, and
/// the triangle pairs whose boxes overlap, over the whole warp, are dealt in turn, a full test a
/// lane: every round of full tests but the last has 32. A pair's contact settles it for the warp.
/// The same triangle pairs decide each pair, so the same answers; the count is a's triangles for
/// each of b's missing a's box and for each row dealt (a contact ends a pair's count at the rows
/// dealt with it, where the CPU's stops at the triangle).
template <class T>
__device__ __forceinline__ void every_triangle_pooled_body(NarrowFrame f, DeviceMeshes<T> m, TriTest test,
                                                           gpu::PairSink hits, gpu::NarrowTally* tally) {
  constexpr unsigned kAll = 0xffffffffu;
  const uint32_t lane = threadIdx.x & 31;
  const uint32_t n = f.candidates(), warps = gridDim.x * blockDim.x / 32;
  gpu::ThreadWork work;
  for (uint32_t base = (blockIdx.x * blockDim.x + threadIdx.x) / 32 * 32; base < n; base += warps * 32) {
    const uint32_t k = base + lane;
    const bool mine = k < n;
    Pair p{};
    CandidateMeshes<T> c{};  // no rows where the lane has no pair
    TriangleBox<T> a_all(Triangle<T>{});
    if (mine) {
      p = f.pairs[k];
      c = candidate_meshes(f, m, p);
      a_all = m.mesh_box[c.a_mesh];
    }
    unsigned long long tests = 0;
    unsigned settled = 0;  // the warp's pairs with a contact, a bit a lane (the same on every lane)
    const unsigned paired = __ballot_sync(kAll, mine);
    const uint32_t rows_most = __reduce_max_sync(kAll, c.b_count);
    for (uint32_t chunk = 0; chunk < rows_most && (paired & ~settled); chunk += 64) {
      // This lane's pair's rows of the chunk that meet a's box, a bit each.
      uint64_t rows = 0;
      if (mine && !(settled >> lane & 1u)) {
        const uint32_t end = min(c.b_count, chunk + 64);
        for (uint32_t j = chunk; j < end; ++j) {
          if (boxes_apart(a_all, TriangleBox<T>(c.b_in_a.apply(m.triangles[c.b_first + j])), c.slack))
            tests += c.a_count;
          else rows |= uint64_t(1) << (j - chunk);
        }
      }
      for (;;) {
        if (settled >> lane & 1u) rows = 0;
        // Deal: level d is the d-th remaining row of each pair that has more than d; this lane
        // takes slot `lane` of the levels in order, so 32 rows, fewer only when the rows run out.
        const uint32_t left = __popcll(rows);
        uint32_t dealt = 0, levels = 0;  // slots filled; levels dealt whole
        unsigned partial = 0;            // the lanes whose row at level `levels` was dealt, if cut short
        uint32_t owner = 32, level = 0;  // whose row this lane takes, and which of its remaining ones
        for (;;) {
          const unsigned at = __ballot_sync(kAll, left > levels);
          if (!at) break;
          const uint32_t count = __popc(at);
          if (lane >= dealt && lane < dealt + count) {
            owner = nth_set_bit(at, lane - dealt);
            level = levels;
          }
          if (dealt + count > 32) {
            partial = at & ((1u << nth_set_bit(at, 32 - dealt)) - 1u);
            dealt = 32;
            break;
          }
          dealt += count;
          ++levels;
          if (dealt == 32) break;
        }
        if (dealt == 0) break;
        // The dealt rows leave their pairs (the lowest first), each settling a's triangles.
        const uint32_t taken = min(left, levels) + (partial >> lane & 1u);
        tests += uint64_t(taken) * c.a_count;
        const uint32_t from = owner & 31;  // any lane where this one takes no row
        const uint64_t owner_rows = __shfl_sync(kAll, rows, from);
        for (uint32_t r = 0; r < taken; ++r) rows &= rows - 1;
        // The owner's frame, and this lane's row moved into it.
        const uint32_t o_a_first = __shfl_sync(kAll, c.a_first, from), o_na = __shfl_sync(kAll, c.a_count, from);
        const uint32_t o_b_first = __shfl_sync(kAll, c.b_first, from);
        const T o_slack = __shfl_sync(kAll, c.slack, from);
        Affine<T> o_b_in_a;
        COLLIDE_UNROLL
        for (int r = 0; r < 3; ++r)
          o_b_in_a.linear.row[r] = {__shfl_sync(kAll, c.b_in_a.linear.row[r].x, from),
                                    __shfl_sync(kAll, c.b_in_a.linear.row[r].y, from),
                                    __shfl_sync(kAll, c.b_in_a.linear.row[r].z, from)};
        o_b_in_a.translation = {__shfl_sync(kAll, c.b_in_a.translation.x, from),
                                __shfl_sync(kAll, c.b_in_a.translation.y, from),
                                __shfl_sync(kAll, c.b_in_a.translation.z, from)};
        const bool has_row = owner < 32;
        Triangle<T> moved{};
        if (has_row) moved = o_b_in_a.apply(m.triangles[o_b_first + chunk + nth_set_bit(owner_rows, level)]);
        const TriangleBox<T> moved_box(moved);
        // a's triangles 64 at a time: the boxes, then the overlapping pairs' full tests dealt out.
        const uint32_t a_most = __reduce_max_sync(kAll, has_row ? o_na : 0u);
        for (uint32_t a_chunk = 0; a_chunk < a_most; a_chunk += 64) {
          uint64_t overlapping = 0;
          if (has_row && !(settled >> owner & 1u)) {
            const uint32_t end = min(o_na, a_chunk + 64);
            for (uint32_t i = a_chunk; i < end; ++i)
              if (!boxes_apart(m.triangle_box[o_a_first + i], moved_box, o_slack))
                overlapping |= uint64_t(1) << (i - a_chunk);
          }
          const WarpBits marked(overlapping);
          const uint32_t total = marked.total();
          for (uint32_t round = 0; round < total; round += 32) {
            const uint32_t item = round + lane;
            const WarpBits::Item pair = marked.find(item);  // the lane holding the row, and a's triangle
            Triangle<T> theirs;
            COLLIDE_UNROLL
            for (int v = 0; v < 3; ++v)
              theirs.v[v] = {__shfl_sync(kAll, moved.v[v].x, pair.lane), __shfl_sync(kAll, moved.v[v].y, pair.lane),
                             __shfl_sync(kAll, moved.v[v].z, pair.lane)};
            const uint32_t t_owner = __shfl_sync(kAll, owner, pair.lane);
            const uint32_t t_a_first = __shfl_sync(kAll, o_a_first, pair.lane);
            const T t_slack = __shfl_sync(kAll, o_slack, pair.lane);
            const bool hit = item < total && !(settled >> t_owner & 1u) &&
                             full_triangle_contact(m.triangles[t_a_first + a_chunk + pair.bit()], theirs, test,
                                                   t_slack);
            settled |= __reduce_or_sync(kAll, hit ? 1u << t_owner : 0u);
          }
        }
      }
    }
    if (mine) {
      if (settled >> lane & 1u) hits.push(p);
      work.add(0, tests, true);
    }
  }
  work.tally(tally);
}
COLLIDE_LAYOUT_KERNELS(every_triangle_pooled)

/// A triangle pair of a candidate whose boxes overlap, left to the full test (`candidate`
/// kUnwritten: a slot of the list that no pair filled).
struct TriangleWork {
  uint32_t candidate, a, b;
};
constexpr uint32_t kUnwritten = 0xffffffffu;

/// What a candidate's listed triangle pairs need: b's triangles move into a's frame by `b_in_a`.
template <class T>
struct ListedPair {
  Affine<T> b_in_a;
  T slack;
};

/// Calls visit(i, j) for each triangle pair of a and b whose boxes overlap, in first_contact_in_box's
/// order (b's triangles moved by b_in_a).
template <class T, class Visit>
__device__ __forceinline__ void for_each_overlapping_box(const TriangleBox<T>& a_all, const TriangleBox<T>* a_boxes,
                                                         uint32_t na, const Triangle<T>* b, uint32_t nb,
                                                         const Affine<T>& b_in_a, T slack, Visit&& visit) {
  for (uint32_t j = 0; j < nb; ++j) {
    const TriangleBox<T> moved_box(b_in_a.apply(b[j]));
    if (boxes_apart(a_all, moved_box, slack)) continue;
    for (uint32_t i = 0; i < na; ++i)
      if (!boxes_apart(a_boxes[i], moved_box, slack)) visit(i, j);
  }
}

/// Listed, first stage: a thread a pair boxes every triangle pair (the boxes first_contact_in_box
/// tests) and lists those that overlap. A pair whose list does not fit is decided whole here by
/// first_contact_in_box, so none is dropped; the tally's listed_work tells the host how large a
/// list the frame wanted. Every triangle pair counts as settled: by its boxes here, or by the
/// full test (second stage).
template <class T>
__global__ void list_overlapping_boxes(NarrowFrame f, DeviceMeshes<T> m, TriTest test, ListedPair<T>* listed_pairs,
                                       unsigned* settled, TriangleWork* work, unsigned long long capacity,
                                       gpu::PairSink hits, gpu::NarrowTally* tally) {
  gpu::ThreadWork done;
  gpu::for_each_candidate<1>(f, [&](uint32_t k, Pair p) {
    const CandidateMeshes<T> c = candidate_meshes(f, m, p);
    const TriangleBox<T>& a_all = m.mesh_box[c.a_mesh];
    const TriangleBox<T>* a_boxes = m.triangle_box + c.a_first;
    const Triangle<T>* b = m.triangles + c.b_first;
    uint32_t overlapping = 0;
    for_each_overlapping_box(a_all, a_boxes, c.a_count, b, c.b_count, c.b_in_a, c.slack,
                             [&](uint32_t, uint32_t) { ++overlapping; });
    done.add(0, uint64_t(c.a_count) * c.b_count, true);
    if (overlapping == 0) return;
    const unsigned long long first = atomicAdd(&tally->listed_work, (unsigned long long)overlapping);
    if (first + overlapping > capacity) {
      // Slots of the list this pair reserved but cannot fill are marked, for the second stage.
      for (unsigned long long slot = first; slot < capacity; ++slot) work[slot].candidate = kUnwritten;
      uint64_t tests = 0;
      if (first_contact_in_box(a_all, a_boxes, m.triangles + c.a_first, c.a_count, b, c.b_count, c.b_in_a, test, tests,
                               c.slack))
        hits.push(p);
      return;
    }
    settled[k] = 0;
    listed_pairs[k] = {c.b_in_a, c.slack};
    unsigned long long slot = first;
    for_each_overlapping_box(a_all, a_boxes, c.a_count, b, c.b_count, c.b_in_a, c.slack, [&](uint32_t i, uint32_t j) {
      work[slot++] = {k, i, j};
    });
  });
  done.tally(tally);
}

/// Listed, second stage: a full test a thread, over the list the first stage filled. A pair's
/// first contact settles it; its other listed triangle pairs are then skipped (`settled` is read
/// while other threads may set it: a stale 0 costs one test, never an answer).
template <class T>
__global__ void test_listed(NarrowFrame f, DeviceMeshes<T> m, TriTest test, const ListedPair<T>* listed_pairs,
                            unsigned* settled, const TriangleWork* work, unsigned long long capacity,
                            const gpu::NarrowTally* tally, gpu::PairSink hits) {
  const unsigned long long n = min(tally->listed_work, capacity);
  for (unsigned long long w = blockIdx.x * blockDim.x + threadIdx.x; w < n; w += gridDim.x * blockDim.x) {
    const TriangleWork item = work[w];
    if (item.candidate == kUnwritten || *(volatile const unsigned*)&settled[item.candidate]) continue;
    const Pair p = f.pairs[item.candidate];
    const ListedPair<T> pair = listed_pairs[item.candidate];
    const Triangle<T>& a = m.triangles[m.first[f.object_mesh[p.i]] + item.a];
    const Triangle<T> moved = pair.b_in_a.apply(m.triangles[m.first[f.object_mesh[p.j]] + item.b]);
    if (full_triangle_contact(a, moved, test, pair.slack) && atomicExch(&settled[item.candidate], 1u) == 0u)
      hits.push(p);
  }
}

/// A warp a candidate: `decide(c, tests)` (every lane of the warp, each adding its own tests)
/// says whether the pair touches; lane 0 pushes it and tallies the warp's tests.
template <class T, class Decide>
__device__ __forceinline__ void decide_by_warp(const NarrowFrame& f, const DeviceMeshes<T>& m, gpu::PairSink hits,
                                               gpu::NarrowTally* tally, Decide&& decide) {
  gpu::ThreadWork work;  // the warp's, on lane 0
  gpu::for_each_candidate<32>(f, [&](uint32_t, Pair p) {
    unsigned long long tests = 0;
    const bool contact = decide(candidate_meshes(f, m, p), tests);
    const unsigned long long warp_tests = gpu::warp_sum(tests);
    if ((threadIdx.x & 31) == 0) {
      if (contact) hits.push(p);
      work.add(0, warp_tests, true);
    }
  });
  work.tally(tally);
}

/// A warp a pair, for frames too small to fill the card one thread a pair: each lane takes b's
/// triangles lane, lane + 32, ..., moves and boxes it once (a box outside a's mesh settles the
/// lane's row) and walks a's triangles; as in every_triangle_batched, each lane runs its box tests
/// until it holds a triangle pair for the full test, and the lanes holding one run it together;
/// the warp stops after the first of these rounds where any lane found a contact. The same tests
/// as every_triangle, so the same answers; a few more of them are made, where lanes go past a
/// contact.
template <class T>
__device__ __forceinline__ void every_triangle_by_warp_body(NarrowFrame f, DeviceMeshes<T> m, TriTest test,
                                                            gpu::PairSink hits, gpu::NarrowTally* tally) {
  const uint32_t lane = threadIdx.x & 31;
  decide_by_warp(f, m, hits, tally, [&](const CandidateMeshes<T>& c, unsigned long long& tests) {
    const Triangle<T>* a = m.triangles + c.a_first;
    const Triangle<T>* b = m.triangles + c.b_first;
    const uint32_t na = c.a_count, nb = c.b_count;
    const Affine<T>& b_in_a = c.b_in_a;
    const T slack = c.slack;
    bool contact = false;
    const TriangleBox<T> a_all = m.mesh_box[c.a_mesh];
    const TriangleBox<T>* a_boxes = m.triangle_box + c.a_first;
    for (uint32_t first = 0; first < nb && !contact; first += 32) {
      bool mine = first + lane < nb;
      Triangle<T> moved{};
      if (mine) moved = b_in_a.apply(b[first + lane]);
      const TriangleBox<T> moved_box(moved);
      if (mine && boxes_apart(a_all, moved_box, slack)) {
        tests += na;
        mine = false;
      }
      for (uint32_t i = 0;;) {
        bool held = false;
        while (mine && !held) {
          if (i == na) {
            mine = false;
            break;
          }
          ++tests;
          if (boxes_apart(a_boxes[i], moved_box, slack)) ++i;
          else held = true;
        }
        const bool hit = held && full_triangle_contact(a[i++], moved, test, slack);
        if (__any_sync(0xffffffffu, hit)) {
          contact = true;
          break;
        }
        if (!__any_sync(0xffffffffu, mine)) break;
      }
    }
    return contact;
  });
}
COLLIDE_LAYOUT_KERNELS(every_triangle_by_warp)

/// A warp a pair, its full tests shared out: each lane moves and boxes a row of b's triangles (b's
/// triangle lane, lane + 32, ...) and boxes it against 64 of a's triangles at a time, marking those
/// whose boxes overlap; the warp then numbers the marked triangle pairs of all its lanes and gives
/// each lane one to test in turn (the row's moved triangle coming by shuffles), so a round of full
/// tests is 32 of the pair's, however they fall on rows. The warp layout's lanes each run their own
/// row's full tests, the row with the most setting the pair's time. The same triangle pairs
/// decide each pair, so the same answers; past a contact a warp has boxed the rest of its chunk.
template <class T>
__device__ __forceinline__ void every_triangle_spread_body(NarrowFrame f, DeviceMeshes<T> m, TriTest test,
                                                           gpu::PairSink hits, gpu::NarrowTally* tally) {
  constexpr unsigned kAll = 0xffffffffu;
  const uint32_t lane = threadIdx.x & 31;
  decide_by_warp(f, m, hits, tally, [&](const CandidateMeshes<T>& c, unsigned long long& tests) {
    const Triangle<T>* a = m.triangles + c.a_first;
    const Triangle<T>* b = m.triangles + c.b_first;
    const TriangleBox<T> a_all = m.mesh_box[c.a_mesh];
    const TriangleBox<T>* a_boxes = m.triangle_box + c.a_first;
    bool contact = false;  // the same on every lane
    for (uint32_t first = 0; first < c.b_count && !contact; first += 32) {
      bool live = first + lane < c.b_count;
      Triangle<T> moved{};
      if (live) moved = c.b_in_a.apply(b[first + lane]);
      const TriangleBox<T> moved_box(moved);
      if (live && boxes_apart(a_all, moved_box, c.slack)) {
        tests += c.a_count;
        live = false;
      }
      for (uint32_t chunk = 0; chunk < c.a_count && !contact; chunk += 64) {
        uint64_t overlapping = 0;
        if (live) {
          const uint32_t end = min(c.a_count, chunk + 64);
          for (uint32_t i = chunk; i < end; ++i)
            if (!boxes_apart(a_boxes[i], moved_box, c.slack)) overlapping |= uint64_t(1) << (i - chunk);
          tests += end - chunk;
        }
        // The marked pairs in lane order.
        const WarpBits marked(overlapping);
        const uint32_t total = marked.total();
        for (uint32_t round = 0; round < total && !contact; round += 32) {
          const uint32_t item = round + lane;
          const WarpBits::Item pair = marked.find(item);  // the lane whose row it is, and a's triangle
          Triangle<T> theirs;
          COLLIDE_UNROLL
          for (int v = 0; v < 3; ++v)
            theirs.v[v] = {__shfl_sync(kAll, moved.v[v].x, pair.lane), __shfl_sync(kAll, moved.v[v].y, pair.lane),
                           __shfl_sync(kAll, moved.v[v].z, pair.lane)};
          const bool hit = item < total && full_triangle_contact(a[chunk + pair.bit()], theirs, test, c.slack);
          contact = __any_sync(kAll, hit);
        }
      }
    }
    return contact;
  });
}
COLLIDE_LAYOUT_KERNELS(every_triangle_spread)

/// The world frame: every triangle moved by its object's pose in double, then rounded to T. a's
/// triangles are moved again for each of b's (a thread has no room for a's moved mesh): about a
/// fifth more arithmetic than the object frame, for a study mode.
template <class T>
__global__ void every_triangle_in_world(NarrowFrame f, const Triangle<double>* triangles, const uint32_t* mesh_first,
                                        const uint32_t* mesh_count, TriTest test, gpu::PairSink hits,
                                        gpu::NarrowTally* tally) {
  gpu::ThreadWork work;
  gpu::for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    const Triangle<double>* a = triangles + mesh_first[f.object_mesh[p.i]];
    const Triangle<double>* b = triangles + mesh_first[f.object_mesh[p.j]];
    const uint32_t na = mesh_count[f.object_mesh[p.i]], nb = mesh_count[f.object_mesh[p.j]];
    const Affine<double>& pa = f.poses[p.i].affine;
    const Affine<double>& pb = f.poses[p.j].affine;
    uint64_t tests = 0;
    bool contact = false;
    for (uint32_t j = 0; j < nb && !contact; ++j) {
      const Triangle<T> bw = cast<T>(pb.apply(b[j]));
      for (uint32_t i = 0; i < na && !contact; ++i) {
        ++tests;
        contact = triangles_intersect(test, cast<T>(pa.apply(a[i])), bw);
      }
    }
    if (contact) hits.push(p);
    work.add(0, tests, true);
  });
  work.tally(tally);
}

template <class T>
class GpuAllTriangles final : public gpu::GpuNarrowPhase {
  using Kernel = void (*)(NarrowFrame, DeviceMeshes<T>, TriTest, gpu::PairSink, gpu::NarrowTally*);

 public:
  GpuAllTriangles(const StrategyOptions& options, const AllTrianglesOptions& own)
      : GpuNarrowPhase(options), own_(own),
        by_warp_(capped(TriangleLayout::Warp) ? every_triangle_by_warp_capped<T> : every_triangle_by_warp<T>),
        batched_(capped(TriangleLayout::Batched) ? every_triangle_batched_capped<T> : every_triangle_batched<T>),
        pooled_(capped(TriangleLayout::Pooled) ? every_triangle_pooled_capped<T> : every_triangle_pooled<T>),
        spread_(capped(TriangleLayout::Spread) ? every_triangle_spread_capped<T> : every_triangle_spread<T>),
        resident_threads_(gpu::resident_threads()),
        batched_threads_(gpu::resident_threads_of(batched_, options.block_size)),
        pooled_threads_(gpu::resident_threads_of(pooled_, options.block_size)) {}

 protected:
  void prepare_meshes(const SceneGeometry& geometry) override {
    // The host's T triangles and boxes (the same rows settled), laid end to end.
    const LeafMeshes<T> leaf(geometry.meshes);
    std::vector<Triangle<T>> triangles;
    std::vector<TriangleBox<T>> triangle_boxes;
    std::vector<Triangle<double>> model;  // the world frame moves the model triangles in double
    std::vector<uint32_t> first, count;
    for (std::size_t m = 0; m < leaf.triangles.size(); ++m) {
      first.push_back(uint32_t(triangles.size()));
      count.push_back(uint32_t(leaf.triangles[m].size()));
      triangles.insert(triangles.end(), leaf.triangles[m].begin(), leaf.triangles[m].end());
      triangle_boxes.insert(triangle_boxes.end(), leaf.triangle_boxes[m].begin(), leaf.triangle_boxes[m].end());
      if (world()) model.insert(model.end(), geometry.meshes[m].begin(), geometry.meshes[m].end());
    }
    triangles_.upload(triangles.data(), triangles.size(), nullptr);
    mesh_box_.upload(leaf.boxes.data(), leaf.boxes.size(), nullptr);
    triangle_box_.upload(triangle_boxes.data(), triangle_boxes.size(), nullptr);
    if (world()) model_.upload(model.data(), model.size(), nullptr);
    mesh_first_.upload(first.data(), first.size(), nullptr);
    mesh_count_.upload(count.data(), count.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // the host vectors go out of scope
  }
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    if (world()) {
      launch(frame.launch_count, 0, every_triangle_in_world<T>, frame, model_.data(), mesh_first_.data(),
             mesh_count_.data(), options_.triangle_test, hits, tally);
      return;
    }
    switch (layout(frame)) {
      case TriangleLayout::Warp:
        launch(std::size_t(frame.launch_count) * 32, 0, by_warp_, frame, meshes(), options_.triangle_test, hits, tally);
        return;
      case TriangleLayout::Spread:
        launch(std::size_t(frame.launch_count) * 32, 0, spread_, frame, meshes(), options_.triangle_test, hits, tally);
        return;
      case TriangleLayout::Batched:
        // No more threads than the card holds at once: each lane then takes several pairs in turn.
        launch(std::min<std::size_t>(frame.launch_count, batched_threads_), 0, batched_, frame, meshes(),
               options_.triangle_test, hits, tally);
        return;
      case TriangleLayout::Pooled:
        // A warp a batch of 32 pairs, as many warps as the card holds, each taking batches in turn.
        launch(std::min<std::size_t>(frame.launch_count, pooled_threads_), 0, pooled_, frame, meshes(),
               options_.triangle_test, hits, tally);
        return;
      case TriangleLayout::Thread:
        launch(frame.launch_count, 0, every_triangle<T>, frame, meshes(), options_.triangle_test, hits, tally);
        return;
      default: break;
    }
    // Listed. The list is sized for the last frame's wants and a quarter more (frames change
    // little), or the initial capacity.
    const unsigned long long wanted = last_tally().listed_work;
    const std::size_t initial = own_.work_capacity ? own_.work_capacity
                                                   : kPolicy.listed_per_candidate * std::size_t(frame.launch_count);
    work_capacity_ = std::max({work_capacity_, initial, std::size_t(wanted + wanted / 4)});
    work_.reserve(work_capacity_);
    listed_pairs_.reserve(frame.count);
    settled_.reserve(frame.count);
    launch(frame.launch_count, 0, list_overlapping_boxes<T>, frame, meshes(), options_.triangle_test,
           listed_pairs_.data(), settled_.data(), work_.data(), (unsigned long long)work_capacity_, hits, tally);
    // The list's length is on the device: as many threads as the card holds loop over it.
    launch(resident_threads_, 0, test_listed<T>, frame, meshes(), options_.triangle_test, listed_pairs_.data(),
           settled_.data(), work_.data(), (unsigned long long)work_capacity_, tally, hits);
  }

 private:
  bool world() const { return options_.frame == Frame::World; }
  bool capped(TriangleLayout layout) const {
    if (own_.register_cap >= 0) return own_.register_cap != 0;
    return layout != kPolicy.uncapped_by_default;
  }
  DeviceMeshes<T> meshes() const {
    return {triangles_.data(), mesh_box_.data(), triangle_box_.data(), mesh_first_.data(), mesh_count_.data()};
  }
  // Below a few times the threads the card holds at once, a thread a pair leaves it idle and each
  // pair's tests in a row set the frame's time: a warp a pair then, its full tests shared out
  // (spread). Above, a warp pools 32 pairs' work (pooled).
  TriangleLayout layout(const NarrowFrame& frame) const {
    if (own_.layout != TriangleLayout::Auto) return own_.layout;
    return std::size_t(frame.launch_count) * 32 <= kPolicy.spread_within_resident_times * resident_threads_
               ? TriangleLayout::Spread
               : TriangleLayout::Pooled;
  }
  AllTrianglesOptions own_;
  const Kernel by_warp_, batched_, pooled_, spread_;  // with the options' register cap
  const std::size_t resident_threads_;
  const std::size_t batched_threads_;  // every_triangle_batched's threads resident at once
  const std::size_t pooled_threads_;   // every_triangle_pooled's
  gpu::DeviceBuffer<Triangle<double>> model_;
  gpu::DeviceBuffer<Triangle<T>> triangles_;
  gpu::DeviceBuffer<TriangleBox<T>> mesh_box_;      // a row of b's triangles outside it is settled at once
  gpu::DeviceBuffer<TriangleBox<T>> triangle_box_;  // each triangle's, in mesh order
  gpu::DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
  // Listed: the list, and per candidate its moved frame and whether a contact settled it.
  std::size_t work_capacity_ = 0;
  gpu::DeviceBuffer<TriangleWork> work_;
  gpu::DeviceBuffer<ListedPair<T>> listed_pairs_;
  gpu::DeviceBuffer<unsigned> settled_;
};

}  // namespace

OptionSchema gpu_all_triangles_options() {
  std::vector<std::string> layouts;
  for (const auto& [layout, name] : kLayoutNames) layouts.emplace_back(name);
  return {{.name = "triangle-layout",
           .help = "gpu-all-triangles: a warp a pair (warp), a thread a pair (thread), a thread a pair whose warp runs "
                   "its lanes' full tests together (batched), a warp dealing out its 32 pairs' rows and full tests "
                   "(pooled), the triangle pairs whose boxes overlap listed, then a full test a thread (listed), or a "
                   "warp a pair sharing out its full tests a lane (spread); auto: spread for small frames, else pooled",
           .default_value = "auto",
           .choices = layouts,
           .case_key = "layout"},
          {.name = "register-cap",
           .help = "gpu-all-triangles, warp, batched, pooled and spread layouts: registers a thread may use, 0 (the "
                   "compiler's choice) or " +
                   std::to_string(kCappedRegisters) +
                   " (twice the resident warps in double, spilling the rest); auto: 0 for batched, " +
                   std::to_string(kCappedRegisters) + " for the others",
           .default_value = "auto",
           .choices = {"auto", "0", std::to_string(kCappedRegisters)},
           .case_key = "registers"},
          {.name = "triangle-work-capacity",
           .help = "gpu-all-triangles, listed: triangle pairs the list holds at first (0: " +
                   std::to_string(kPolicy.listed_per_candidate) + " a candidate; it grows)",
           .default_value = "0",
           .min = 0,
           .max = std::numeric_limits<int32_t>::max()}};
}

Policy gpu_all_triangles_policy() {
  Policy capped = Policy::array();
  for (TriangleLayout l : kPolicy.compiled_capped) capped.push_back(name_of(l));
  return {{"auto_layout", {{"spread_within_resident_times", kPolicy.spread_within_resident_times}, {"else", "pooled"}}},
          {"capped_registers", kPolicy.capped_registers},
          {"compiled_capped", capped},
          {"uncapped_by_default", name_of(kPolicy.uncapped_by_default)},
          {"listed_per_candidate", kPolicy.listed_per_candidate}};
}

std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options, const OptionValues& values) {
  AllTrianglesOptions own;
  for (const auto& [layout, name] : kLayoutNames)
    if (values.text("triangle-layout") == name) own.layout = layout;
  own.register_cap = values.text("register-cap") == "auto" ? -1 : int(values.integer("register-cap"));
  own.work_capacity = std::size_t(values.integer("triangle-work-capacity"));
  gpu::require_device("gpu-all-triangles");
  if (options.frame == Frame::World && options.precision != Precision::Float && options.precision != Precision::Double)
    throw UnsupportedError("the world frame is for float and double, not " + std::string(to_string(options.precision)));
  return gpu::make_in_precision<GpuAllTriangles>(options, "all-triangles", /*float_stage=*/true, own);
}

}  // namespace collide
