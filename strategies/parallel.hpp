#pragma once
// A frame's CPU work spread over threads (OpenMP), with results that do not depend on how many:
// - loops over positions cut into parts, each part walking its positions in order and appending to
//   its own buffer, the buffers then joined in part order: the output one thread would give;
// - sorts of values under a total order (equal values are identical), so that the sorted sequence
//   is the one there is;
// - sums over fixed blocks, added in block order, so that rounding does not follow the thread count.
// Host code only: the .cpp files that include it are built with OpenMP (none is a .cu file). Built
// without OpenMP, everything runs on one thread with the same results.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <span>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "collide/bounds.hpp"
#include "collide/scene.hpp"

namespace collide::parallel {

/// The calling thread's index in the parallel region it runs in (0 outside one).
inline int thread_index() {
#ifdef _OPENMP
  return omp_get_thread_num();
#else
  return 0;
#endif
}

/// Where the i-th of `parts` near-equal parts of [0, n) begins (i = parts gives n).
inline std::size_t part_begin(std::size_t n, std::size_t parts, std::size_t i) {
  return n / parts * i + n % parts * i / parts;  // n * i / parts, without n * i's overflow
}

/// Positions a thread takes at the least: below this, threads cost more than they save.
inline constexpr std::size_t kLeastPerThread = 2048;

/// The threads worth starting for n positions, from 1 to `threads`.
inline int threads_for(std::size_t n, int threads) {
  const std::size_t useful = std::max<std::size_t>(1, n / kLeastPerThread);
  return int(std::max<std::size_t>(1, std::min<std::size_t>(std::size_t(std::max(threads, 1)), useful)));
}

/// Calls body(i) for i in [0, count) on up to `threads` threads, `dynamic` handing out one index at a
/// time (parts of uneven work), else a fixed share each. The first exception in index order is
/// rethrown once every thread has stopped.
template <class Body>
void for_each_index(std::size_t count, int threads, bool dynamic, Body&& body) {
  if (threads <= 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) body(i);
    return;
  }
  std::exception_ptr error;
  std::size_t error_at = count;
  const auto guarded = [&](std::size_t i) {
    try {
      body(i);
    } catch (...) {
#pragma omp critical(collide_parallel_error)
      if (i < error_at) {
        error_at = i;
        error = std::current_exception();
      }
    }
  };
  const long long n = (long long)count;
  if (dynamic) {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (long long i = 0; i < n; ++i) guarded(std::size_t(i));
  } else {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (long long i = 0; i < n; ++i) guarded(std::size_t(i));
  }
  if (error) std::rethrow_exception(error);
}

/// Calls body(begin, end) for `parts` contiguous parts of [0, n) on up to `threads` threads.
template <class Body>
void for_parts(std::size_t n, std::size_t parts, int threads, bool dynamic, Body&& body) {
  for_each_index(parts, threads, dynamic,
                 [&](std::size_t p) { body(part_begin(n, parts, p), part_begin(n, parts, p + 1)); });
}

/// Parts a loop of uneven work is cut into: several a thread, handed out as threads free up.
inline std::size_t uneven_parts(std::size_t n, int threads) {
  return threads <= 1 ? 1 : std::min<std::size_t>(n, std::size_t(threads) * 16);
}

/// Runs body(begin, end, part_out) over parts of [0, n), each appending to its own buffer, and
/// replaces `out` with the buffers joined in part order: what body(0, n, out) would give, for any
/// thread count. `buffers` is kept between calls (their memory reused).
template <class T, class Body>
void gather(std::size_t n, int threads, std::vector<std::vector<T>>& buffers, std::vector<T>& out, Body&& body) {
  const int t = threads_for(n, threads);
  out.clear();
  if (t <= 1) {
    body(std::size_t(0), n, out);
    return;
  }
  const std::size_t parts = uneven_parts(n, t);
  if (buffers.size() < parts) buffers.resize(parts);
  std::vector<std::size_t> offset(parts + 1, 0);
  for_each_index(parts, t, true, [&](std::size_t p) {
    buffers[p].clear();
    body(part_begin(n, parts, p), part_begin(n, parts, p + 1), buffers[p]);
  });
  for (std::size_t p = 0; p < parts; ++p) offset[p + 1] = offset[p] + buffers[p].size();
  out.resize(offset[parts]);
  for_each_index(parts, t, false,
                 [&](std::size_t p) { std::copy(buffers[p].begin(), buffers[p].end(), out.begin() + offset[p]); });
}

/// Decides each candidate on as many threads as `states` holds, each thread with its own state
/// (kept between frames: stacks, scratch, counters): decide(state, pair) says whether the pair
/// collides. Replaces `out` with the colliding candidates in candidate order, for any thread count.
template <class State, class Decide>
void decide_pairs(std::span<const Pair> candidates, std::vector<State>& states, std::vector<uint8_t>& hits,
                  std::vector<Pair>& out, Decide&& decide) {
  out.clear();
  const std::size_t n = candidates.size();
  const int t = std::min(int(states.size()), int(std::max<std::size_t>(1, n / 64)));
  if (t <= 1) {
    for (const Pair& p : candidates)
      if (decide(states[0], p)) out.push_back(p);
    return;
  }
  hits.assign(n, 0);
  // Pairs vary in cost by orders of magnitude (a first contact found at once, or a deep walk):
  // small parts, handed out as threads free up.
  const std::size_t parts = std::min<std::size_t>(n, std::size_t(t) * 64);
  for_parts(n, parts, t, true, [&](std::size_t begin, std::size_t end) {
    State& state = states[std::size_t(thread_index())];
    for (std::size_t k = begin; k < end; ++k) hits[k] = decide(state, candidates[k]) ? 1 : 0;
  });
  for (std::size_t k = 0; k < n; ++k)
    if (hits[k]) out.push_back(candidates[k]);
}

/// The threads' counters of decide_pairs' states, summed (each state's `counters`, with add()).
template <class State>
auto summed_counters(const std::vector<State>& states) {
  decltype(State::counters) sum{};
  for (const State& state : states) sum.add(state.counters);
  return sum;
}

/// Sorts `v` on up to `threads` threads. `less` must be a total order on the values (equal values
/// identical), so that the result is the one sorted sequence. Each thread sorts a part; splitters
/// sampled from the sorted parts deal each value range to one thread, which merges its share of
/// every part into place. `scratch` is room kept between calls.
template <class T, class Less = std::less<T>>
void sort(std::vector<T>& v, std::vector<T>& scratch, int threads, Less less = {}) {
  const std::size_t n = v.size();
  const int t = threads_for(n, threads);
  if (t <= 1) {
    std::sort(v.begin(), v.end(), less);
    return;
  }
  const std::size_t parts = std::size_t(t);
  const auto begin_of = [&](std::size_t p) { return part_begin(n, parts, p); };
  for_each_index(parts, t, false,
                 [&](std::size_t p) { std::sort(v.begin() + begin_of(p), v.begin() + begin_of(p + 1), less); });
  // t samples from each sorted part, every t-th of them sorted: t - 1 splitters.
  std::vector<T> samples;
  samples.reserve(parts * parts);
  for (std::size_t p = 0; p < parts; ++p) {
    const std::size_t b = begin_of(p), length = begin_of(p + 1) - b;
    for (std::size_t s = 0; s < parts; ++s) samples.push_back(v[b + length * s / parts]);
  }
  std::sort(samples.begin(), samples.end(), less);
  // cut[p * (parts + 1) + d]: where part p's share of range d begins (d = parts: the part's end).
  std::vector<std::size_t> cut(parts * (parts + 1));
  for_each_index(parts, t, false, [&](std::size_t p) {
    const auto first = v.begin() + begin_of(p), last = v.begin() + begin_of(p + 1);
    cut[p * (parts + 1)] = begin_of(p);
    for (std::size_t d = 1; d < parts; ++d)
      cut[p * (parts + 1) + d] = std::size_t(std::lower_bound(first, last, samples[d * parts], less) - v.begin());
    cut[p * (parts + 1) + parts] = begin_of(p + 1);
  });
  std::vector<std::size_t> offset(parts + 1, 0);
  for (std::size_t d = 0; d < parts; ++d) {
    std::size_t size = 0;
    for (std::size_t p = 0; p < parts; ++p) size += cut[p * (parts + 1) + d + 1] - cut[p * (parts + 1) + d];
    offset[d + 1] = offset[d] + size;
  }
  scratch.resize(n);
  for_each_index(parts, t, false, [&](std::size_t d) {
    // This range's share of each part, side by side, then merged pairwise: runs of sorted values.
    std::vector<std::size_t> runs = {offset[d]};
    for (std::size_t p = 0; p < parts; ++p) {
      const auto from = v.begin() + cut[p * (parts + 1) + d], to = v.begin() + cut[p * (parts + 1) + d + 1];
      std::copy(from, to, scratch.begin() + runs.back());
      runs.push_back(runs.back() + std::size_t(to - from));
    }
    for (std::size_t width = 1; width < parts; width *= 2)
      for (std::size_t r = 0; r + width < parts; r += 2 * width)
        std::inplace_merge(scratch.begin() + runs[r], scratch.begin() + runs[r + width],
                           scratch.begin() + runs[std::min(r + 2 * width, parts)], less);
  });
  v.swap(scratch);
}

/// frame_extent (collide/bounds.hpp) over fixed blocks on up to `threads` threads: the minima,
/// maxima and sizes are those of frame_extent, the sums are added block by block in block order,
/// the same for any thread count.
inline FrameExtent frame_extent(const Aabb* boxes, std::size_t n, int threads) {
  constexpr std::size_t kBlock = 16384;
  const std::size_t blocks = (n + kBlock - 1) / kBlock;
  if (blocks <= 1) return collide::frame_extent(boxes, n);
  std::vector<FrameExtent> partial(blocks);
  for_each_index(blocks, threads_for(n, threads), false, [&](std::size_t b) {
    partial[b] = collide::frame_extent(boxes + b * kBlock, std::min(kBlock, n - b * kBlock));
  });
  FrameExtent e = partial[0];
  for (std::size_t b = 1; b < blocks; ++b)
    for (int k = 0; k < 3; ++k) {
      const FrameExtent& p = partial[b];
      e.lo[k] = std::min(e.lo[k], p.lo[k]);
      e.hi[k] = std::max(e.hi[k], p.hi[k]);
      e.extent[k] = std::max(e.extent[k], p.extent[k]);
      e.sum[k] += p.sum[k];
      e.sum_sq[k] += p.sum_sq[k];
    }
  return e;
}

}  // namespace collide::parallel
