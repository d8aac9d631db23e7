#include <thrust/binary_search.h>
#include <thrust/execution_policy.h>
#include <algorithm>
#include <bit>
#include <chrono>
#include <cmath>
#include <cub/block/block_radix_sort.cuh>
#include <cub/device/device_radix_sort.cuh>
#include <stdexcept>
#include <vector>

#include "collide/error.hpp"
#include "collide/timing.hpp"
#include "gpu_narrow_phase.cuh"
#include "strategies/narrow/spheres/capsule_rule.hpp"
#include "strategies/narrow/spheres/convex_contact.hpp"
#include "strategies/narrow/spheres/sphere_contact.hpp"

namespace collide::gpu {

GpuNarrowPhase::GpuNarrowPhase(const StrategyOptions& options) : options_(options), published_hits_(kPublishedHits) {
  require_block_size(options);
  tally_.reserve(2);
  COLLIDE_CUDA_CHECK(cudaMemset(tally_.data(), 0, 2 * sizeof(NarrowTally)));
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
}

void GpuNarrowPhase::prepare(const SceneGeometry& geometry) {
  stream_ = own_stream_;
  object_mesh_.upload(geometry.object_mesh.data(), geometry.object_count(), nullptr);
  if (bounded()) {
    const std::vector<double> radius = mesh_radii(geometry.meshes);
    mesh_radius_.upload(radius.data(), radius.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // before `radius` goes
  }
  poses_.emplace(uint32_t(geometry.object_count()), options_.uploads_ahead(), options_.pose_upload);
  object_bits_ =
      std::max<uint32_t>(1, uint32_t(std::bit_width(uint64_t(std::max<std::size_t>(geometry.object_count(), 1) - 1))));
  prepare_meshes(geometry);
  object_count_ = uint32_t(geometry.object_count());
  any_capsule_ = false;
  if (analytic_spheres_) {
    std::vector<DeviceSphere> spheres(geometry.meshes.size(), DeviceSphere{{0, 0, 0}, 0, 0});
    for (std::size_t m = 0; m < spheres.size(); ++m) {
      const AnalyticShape shape = geometry.shape_of_mesh(m);
      if (shape.kind == AnalyticShape::Kind::Sphere) spheres[m] = {shape.center, shape.radius, 0};
      if (shape.kind == AnalyticShape::Kind::Capsule) spheres[m] = {shape.center, shape.radius, shape.half_length};
      any_capsule_ = any_capsule_ || shape.kind == AnalyticShape::Kind::Capsule;
    }
    spheres_.upload(spheres.data(), spheres.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // before `spheres` goes
    prepare_polytopes(geometry);
  } else {
    any_polytope_ = false;
  }
  if (options_.keep_unmoved) {
    seen_poses_.reserve(std::max<uint32_t>(object_count_, 1));
    moved_.reserve(std::max<uint32_t>(object_count_, 1));
  }
  watching_ = false;
  probe_countdown_ = 0;
  poses_recorded_ = false;
  last_hits_ = LastHits::None;
  last_rest_ = 0;
  last_shapes_left_ = 0;
  // Set-up is not part of any frame.
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
  counters_ = {};
  // Guesses from another scene's frames would only cost time: none.
  last_tally_ = {};
  last_candidates_ = 0;
}

void GpuNarrowPhase::prepare_polytopes(const SceneGeometry& geometry) {
  std::vector<DevicePolytope> table(geometry.meshes.size(), DevicePolytope{0, 0, 0, 0, 0, 0, {0, 0, 0}, 0, 0});
  std::vector<Vec3<double>> vertices, normals;
  std::vector<double> offsets;
  std::vector<ConvexPolytope::Edge> edges;
  any_polytope_ = false;
  for (std::size_t m = 0; m < table.size(); ++m) {
    const AnalyticShape shape = geometry.shape_of_mesh(m);
    std::optional<ConvexPolytope> box;
    const ConvexPolytope* polytope = nullptr;
    if (shape.kind == AnalyticShape::Kind::Convex && shape.polytope && every_polytope_) {
      polytope = shape.polytope.get();
    } else if (shape.kind == AnalyticShape::Kind::Box) {
      std::string why;  // a box's mesh that is no polytope stays a mesh, decided on its triangles
      box = convex_polytope_of_mesh(geometry.meshes[m], why);
      if (box) polytope = &*box;
    }
    if (!polytope) continue;
    any_polytope_ = true;
    table[m] = {uint32_t(vertices.size()),
                uint32_t(polytope->vertices.size()),
                uint32_t(normals.size()),
                uint32_t(polytope->normals.size()),
                uint32_t(edges.size()),
                uint32_t(polytope->edges.size()),
                polytope->center,
                polytope->radius,
                uint32_t(shape.kind == AnalyticShape::Kind::Box)};
    vertices.insert(vertices.end(), polytope->vertices.begin(), polytope->vertices.end());
    normals.insert(normals.end(), polytope->normals.begin(), polytope->normals.end());
    offsets.insert(offsets.end(), polytope->offsets.begin(), polytope->offsets.end());
    edges.insert(edges.end(), polytope->edges.begin(), polytope->edges.end());
  }
  if (!any_polytope_) return;
  polytopes_.upload(table.data(), table.size(), nullptr);
  polytope_vertices_.upload(vertices.data(), vertices.size(), nullptr);
  polytope_normals_.upload(normals.data(), normals.size(), nullptr);
  polytope_offsets_.upload(offsets.data(), offsets.size(), nullptr);
  polytope_edges_.upload(edges.data(), std::max<std::size_t>(edges.size(), 1), nullptr);
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // before the host arrays go
}

void GpuNarrowPhase::collide(const Candidates& candidates, std::vector<Pair>& out) {
  if (candidates.where == Handoff::Host) collide_from_host(candidates.host_poses, candidates.host_pairs, out);
  else collide_on_device(candidates, out);
}

void GpuNarrowPhase::collide_from_host(std::span<const Pose> poses, std::span<const Pair> candidates,
                                       std::vector<Pair>& out) {
  stream_ = own_stream_;
  launches_ = {};
  const auto stage_start = std::chrono::steady_clock::now();
  staged_pairs_.reserve(std::max<std::size_t>(candidates.size(), 1));
  std::copy(candidates.begin(), candidates.end(), staged_pairs_.data());
  stage_seconds_ = seconds_since(stage_start);
  plan_unmoved(/*on_device=*/false, /*repeats_frame=*/false);
  upload_.begin(stream_);
  poses_->stage_and_upload(poses, stream_, launches_);  // its slices staged as the earlier ones go up
  stage_seconds_ += poses_->stage_seconds();
  uploaded_pairs_.upload(staged_pairs_.data(), candidates.size(), stream_);
  if (!candidates.empty()) launches_.add();
  upload_.end(stream_);
  run({uploaded_pairs_.data(), uint32_t(candidates.size()), poses_->data(), object_mesh_.data(),
       bounded() ? mesh_radius_.data() : nullptr},
      out);
}

void GpuNarrowPhase::collide_on_device(const Candidates& candidates, std::vector<Pair>& out) {
  stream_ = own_stream_;
  launches_ = {};
  stage_seconds_ = 0;
  upload_.skip();
  NarrowFrame frame{candidates.device_pairs, uint32_t(candidates.count), candidates.device_poses, object_mesh_.data(),
                    bounded() ? mesh_radius_.data() : nullptr};
  if (candidates.pending_count) {
    stream_ = candidates.stream;  // behind the broad phase's work, without the host waiting for it
    frame.pending_count = candidates.pending_count;
    // Candidates change little from frame to frame; a quarter more than the last frame's covers
    // most in one pass of the kernels' loops.
    frame.launch_count = uint32_t(
        std::min<std::size_t>(candidates.count, std::max<std::size_t>(last_candidates_ + last_candidates_ / 4, 1024)));
  }
  plan_unmoved(/*on_device=*/true, candidates.repeats_frame);
  run(frame, out);
}

std::optional<DeviceProfile> GpuNarrowPhase::last_profile() const {
  DeviceProfile p = profile_;
  p.transfer_seconds = upload_.seconds() + download_.seconds();
  p.device_seconds = compute_.seconds();
  return p;
}

void GpuNarrowPhase::settle_deferred(const NarrowFrame&, const uint32_t*, uint32_t, PairSink, NarrowTally*) {
  throw std::logic_error("a GPU narrow phase deferred pairs but has no walk to settle them");
}

namespace {

// A frame of few hits has them sorted by one block as it publishes them: no launch more, and the
// host's sort leaves the frame's path (docs/decisions/hits-sorted-on-device.md). Keys
// pack (i, j) into 2 x object_bits bits, so the sort's passes cover only those. Canonical pairs
// have i < j, so no key has those bits all ones: keys of all ones (empty slots) sort last.
constexpr int kPublishThreads = 256, kSortedPerThread = 16;
constexpr uint32_t kSortedInBlock = kPublishThreads * kSortedPerThread;
constexpr unsigned long long kEmptySlot = ~0ull;

__device__ __forceinline__ unsigned long long hit_key(Pair p, uint32_t object_bits) {
  return (static_cast<unsigned long long>(p.i) << object_bits) | p.j;
}
__device__ __forceinline__ Pair hit_of_key(unsigned long long key, uint32_t object_bits) {
  return {uint32_t(key >> object_bits), uint32_t(key & ((1ull << object_bits) - 1))};
}

// A frame's n hits sorted by the block, kItems a thread, into host_hits.
template <int kItems, class Storage>
__device__ __forceinline__ void sort_in_block(const Pair* hits, uint32_t n, uint32_t object_bits, Pair* host_hits,
                                              Storage& storage) {
  unsigned long long keys[kItems];
  for (int k = 0; k < kItems; ++k) {
    const uint32_t slot = threadIdx.x * kItems + k;
    keys[k] = slot < n ? hit_key(hits[slot], object_bits) : kEmptySlot;
  }
  cub::BlockRadixSort<unsigned long long, kPublishThreads, kItems>(storage).SortBlockedToStriped(keys, 0,
                                                                                                 int(2 * object_bits));
  for (int k = 0; k < kItems; ++k) {
    const uint32_t slot = k * kPublishThreads + threadIdx.x;
    if (slot < n) host_hits[slot] = hit_of_key(keys[k], object_bits);
  }
}

// The sort's work goes with its slots, not the hits: a frame of up to a quarter of
// kSortedInBlock hits (the earlier CUDA port's 4096 objects have about 540) sorts a quarter of the slots.
constexpr int kFewSortedPerThread = kSortedPerThread / 4;

__global__ void __launch_bounds__(kPublishThreads)
    publish_frame(const NarrowTally* tally, const Pair* hits, uint32_t object_bits, NarrowTally* host_tally,
                  Pair* host_hits, NarrowTally* next_tally) {
  __shared__ union {
    cub::BlockRadixSort<unsigned long long, kPublishThreads, kSortedPerThread>::TempStorage many;
    cub::BlockRadixSort<unsigned long long, kPublishThreads, kFewSortedPerThread>::TempStorage few;
  } sort_storage;
  const unsigned long long n = tally->hits;
  if (n <= kPublishThreads * kFewSortedPerThread)
    sort_in_block<kFewSortedPerThread>(hits, uint32_t(n), object_bits, host_hits, sort_storage.few);
  else if (n <= kSortedInBlock)
    sort_in_block<kSortedPerThread>(hits, uint32_t(n), object_bits, host_hits, sort_storage.many);
  if (threadIdx.x == 0) {
    *host_tally = *tally;
    *next_tally = NarrowTally{};
  }
}

// The frame's first `slots` hits as sort keys; slots past its count (the host guessed more) empty.
__global__ void pack_hit_keys(const NarrowTally* tally, const Pair* hits, uint32_t slots, uint32_t object_bits,
                              unsigned long long* keys) {
  const unsigned long long n = tally->hits;
  for (uint32_t k = blockIdx.x * blockDim.x + threadIdx.x; k < slots; k += gridDim.x * blockDim.x)
    keys[k] = k < n ? hit_key(hits[k], object_bits) : kEmptySlot;
}

// The tally, and the sorted hits where they all had a slot (the host sorts again where not).
__global__ void publish_sorted(const NarrowTally* tally, const unsigned long long* sorted_keys, uint32_t slots,
                               uint32_t object_bits, NarrowTally* host_tally, Pair* host_hits,
                               NarrowTally* next_tally) {
  const unsigned long long n = tally->hits;
  if (n <= slots)
    for (uint32_t k = blockIdx.x * blockDim.x + threadIdx.x; k < n; k += gridDim.x * blockDim.x)
      host_hits[k] = hit_of_key(sorted_keys[k], object_bits);
  if (blockIdx.x == 0 && threadIdx.x == 0) {
    *host_tally = *tally;
    *next_tally = NarrowTally{};
  }
}

// --static on the device: marks each object whose pose differs in any bit from the one recorded
// (every object, where none was), records the new ones, and counts the unmoved. Bits, not values:
// the same bits give the same answer through the same arithmetic.
__global__ void mark_moved(const DevicePose* poses, uint32_t n, bool compare, DevicePose* seen, uint8_t* moved,
                           NarrowTally* tally) {
  static_assert(sizeof(DevicePose) % sizeof(unsigned long long) == 0, "a pose compared word by word");
  constexpr int kWords = sizeof(DevicePose) / sizeof(unsigned long long);
  unsigned long long unmoved = 0;
  for (uint32_t i = blockIdx.x * blockDim.x + threadIdx.x; i < n; i += gridDim.x * blockDim.x) {
    const auto* now = reinterpret_cast<const unsigned long long*>(poses + i);
    auto* recorded = reinterpret_cast<unsigned long long*>(seen + i);
    unsigned long long words[kWords];
    bool same = compare;
#pragma unroll
    for (int w = 0; w < kWords; ++w) {
      words[w] = now[w];
      if (compare) same = same && words[w] == recorded[w];
    }
    if (!same)
#pragma unroll
      for (int w = 0; w < kWords; ++w) recorded[w] = words[w];
    moved[i] = same ? 0 : 1;
    unmoved += same;
  }
  const unsigned long long sum = warp_sum(unmoved);
  if ((threadIdx.x & 31) == 0 && sum) atomicAdd(&tally->unmoved, sum);
}

// The previous frame's hits, published sorted into mapped host memory, as sort keys on the device.
__global__ void keys_of_published(const Pair* published, uint32_t n, uint32_t object_bits, unsigned long long* keys) {
  for (uint32_t k = blockIdx.x * blockDim.x + threadIdx.x; k < n; k += gridDim.x * blockDim.x)
    keys[k] = hit_key(published[k], object_bits);
}

// Two analytic spheres, their centres and radii in double from similarity poses. Bounded modes
// (the host decides every pair the device reports) drop only pairs proved apart: the distance
// past the touching range by more than the rounding of centres of that magnitude.
__device__ __forceinline__ bool spheres_may_meet(Vec3<double> ca, double ra, Vec3<double> cb, double rb, bool bounded) {
  if (!bounded) return spheres_meet_double(ca, ra, cb, rb);
  const Vec3<double> d = ca - cb;
  const double distance = sqrt(dot(d, d));
  const double magnitude =
      fmax(fmax(fmax(fabs(ca.x), fabs(ca.y)), fmax(fabs(ca.z), fabs(cb.x))), fmax(fabs(cb.y), fabs(cb.z))) + ra + rb;
  const double slack = 1e-12 * magnitude;
  return distance <= ra + rb + slack && distance >= fabs(ra - rb) - slack;
}

// Two analytic capsules (or a capsule and a sphere) by capsule_rule.hpp, in double from similarity
// poses. Bounded modes drop only pairs proved apart: the computed distances are between points of
// the segments, so they exceed the true ones by no more than the rounding of coordinates of that
// magnitude, which the slack covers.
__device__ __forceinline__ bool capsules_may_meet(const WorldCapsule& p, const WorldCapsule& q, bool bounded) {
  if (!bounded) return capsules_meet_double(p, q);
  const double magnitude = fmax(fmax(max_abs(p.a), max_abs(p.b)), fmax(max_abs(q.a), max_abs(q.b))) + p.radius +
                           q.radius;
  const double slack = 1e-12 * magnitude;
  if (sqrt(segment_segment_distance2(p.a, p.b, q.a, q.b)) > p.radius + q.radius + slack) return false;
  const auto inside = [slack](const WorldCapsule& inner, const WorldCapsule& outer) {
    const double far = sqrt(
        fmax(point_segment_distance2(inner.a, outer.a, outer.b), point_segment_distance2(inner.b, outer.a, outer.b)));
    return far < outer.radius - inner.radius - slack;
  };
  return !inside(p, q) && !inside(q, p);
}

// A polytope of the tables as polytopes_meet reads it: in its own model frame, or mapped into
// another object's (each value as it is read, so that no thread needs room for a placed copy).
struct TablePolytope {
  const PolytopeTables& t;
  DevicePolytope p;
  __device__ uint32_t vertex_count() const { return p.vertex_count; }
  __device__ Vec3<double> vertex(uint32_t i) const { return t.vertices[p.first_vertex + i]; }
  __device__ uint32_t face_count() const { return p.face_count; }
  __device__ Vec3<double> normal(uint32_t f) const { return t.normals[p.first_face + f]; }
  __device__ double offset(uint32_t f) const { return t.offsets[p.first_face + f]; }
  __device__ uint32_t edge_count() const { return p.edge_count; }
  __device__ ConvexPolytope::Edge edge(uint32_t e) const { return t.edges[p.first_edge + e]; }
  __device__ Vec3<double> center() const { return p.center; }
  __device__ double radius() const { return p.radius; }
};

struct MappedTablePolytope {
  TablePolytope own;
  RelativeMap map;
  __device__ uint32_t vertex_count() const { return own.vertex_count(); }
  __device__ Vec3<double> vertex(uint32_t i) const { return map.apply(own.vertex(i)); }
  __device__ uint32_t face_count() const { return own.face_count(); }
  __device__ Vec3<double> normal(uint32_t f) const { return map.rotation * own.normal(f); }
  __device__ double offset(uint32_t f) const { return map.scale * own.offset(f) + dot(normal(f), map.translation); }
  __device__ uint32_t edge_count() const { return own.edge_count(); }
  __device__ ConvexPolytope::Edge edge(uint32_t e) const {
    const ConvexPolytope::Edge edge = own.edge(e);
    return {edge.a, edge.b, map.rotation * edge.n0, map.rotation * edge.n1, map.rotation * edge.arc};
  }
  __device__ Vec3<double> center() const { return map.apply(own.center()); }
  __device__ double radius() const { return map.scale * own.radius(); }
};

// The pre-decision: a candidate of two unmoved objects keeps last frame's answer (moved non-null),
// a pair of two analytic spheres is decided as spheres (spheres non-null); one of capsules (or a
// capsule and a sphere), and in double and float one of two polytopes (analytic convex polytopes or
// boxes; polytopes non-null), goes to `shapes_left`, for decide_shape_pairs; the others go on, in
// `rest`, to the strategy's kernels. The bounded modes leave polytopes to the
// kernels: the host's exact answer for them is on their triangles.
__global__ void predecide_pairs(NarrowFrame f, const uint8_t* moved, const unsigned long long* last_keys,
                                uint32_t last_count, uint32_t object_bits, const DeviceSphere* spheres,
                                const DevicePolytope* polytopes, bool bounded, PairSink hits, PairSink rest,
                                PairSink shapes_left, NarrowTally* tally) {
  WarpBatchedPush<> hit(hits), later(rest), shape_pair(shapes_left);
  unsigned long long kept = 0, shape_pairs = 0;
  for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    if (moved && !moved[p.i] && !moved[p.j]) {
      ++kept;
      if (thrust::binary_search(thrust::seq, last_keys, last_keys + last_count, hit_key(p, object_bits))) hit(p);
      return;
    }
    if (spheres) {
      const DeviceSphere a = spheres[f.object_mesh[p.i]], b = spheres[f.object_mesh[p.j]];
      const DevicePose& pa = f.poses[p.i];
      const DevicePose& pb = f.poses[p.j];
      if (a.radius > 0 && b.radius > 0 && pa.scale > 0 && pb.scale > 0) {
        ++shape_pairs;
        if (a.half_length > 0 || b.half_length > 0) shape_pair(p);  // decide_shape_pairs
        else if (spheres_may_meet(pa.affine.apply(a.center), pa.scale * a.radius, pb.affine.apply(b.center),
                                  pb.scale * b.radius, bounded))
          hit(p);
        return;
      }
    }
    if (polytopes && !bounded && polytopes[f.object_mesh[p.i]].face_count > 0 &&
        polytopes[f.object_mesh[p.j]].face_count > 0 && f.poses[p.i].scale > 0 && f.poses[p.j].scale > 0) {
      ++shape_pairs;
      shape_pair(p);  // decide_shape_pairs
      return;
    }
    later(p);
  });
  hit.flush();
  later.flush();
  shape_pair.flush();
  const unsigned long long kept_sum = warp_sum(kept), shape_sum = warp_sum(shape_pairs);
  if ((threadIdx.x & 31) == 0) {
    if (kept_sum) atomicAdd(&tally->kept, kept_sum);
    if (shape_sum) atomicAdd(&tally->pairs_tested, shape_sum);  // a sphere pair takes no box or triangle test
  }
}

// The pre-decision's pairs of capsules (or a capsule and a sphere), by capsule_rule.hpp in double
// from similarity poses, and of two polytopes, by the host's own test (polytopes_meet), each in the
// frame of the polytope that is no box where one is a box, as `shapes` decides them: the same
// rounding. A kernel apart from the pre-decision, whose registers then serve its spheres' tests.
__global__ void decide_shape_pairs(NarrowFrame f, const DeviceSphere* spheres, PolytopeTables polytopes, bool bounded,
                                   PairSink hits) {
  WarpBatchedPush<> hit(hits);
  for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    const DevicePose* pa = &f.poses[p.i];
    const DevicePose* pb = &f.poses[p.j];
    if (spheres) {
      const DeviceSphere a = spheres[f.object_mesh[p.i]], b = spheres[f.object_mesh[p.j]];
      if (a.radius > 0 && b.radius > 0) {
        const Vec3<double> axis_a{0, a.half_length, 0}, axis_b{0, b.half_length, 0};
        const WorldCapsule ca{pa->affine.apply(a.center - axis_a), pa->affine.apply(a.center + axis_a),
                              pa->scale * a.radius};
        const WorldCapsule cb{pb->affine.apply(b.center - axis_b), pb->affine.apply(b.center + axis_b),
                              pb->scale * b.radius};
        if (capsules_may_meet(ca, cb, bounded)) hit(p);
        return;
      }
    }
    DevicePolytope a = polytopes.polytopes[f.object_mesh[p.i]], b = polytopes.polytopes[f.object_mesh[p.j]];
    if (a.box && !b.box) {
      const DevicePolytope t = a;
      a = b;
      b = t;
      const DevicePose* u = pa;
      pa = pb;
      pb = u;
    }
    if (polytopes_meet(TablePolytope{polytopes, a}, MappedTablePolytope{{polytopes, b}, relative_map(*pa, *pb)}))
      hit(p);
  });
  hit.flush();
}

}  // namespace

void GpuNarrowPhase::plan_unmoved(bool on_device, bool repeats_frame) {
  repeat_pass_ = repeats_frame;
  if (repeats_frame) return;
  unmoved_plan_ = {};
  if (!options_.keep_unmoved || !on_device) {
    poses_recorded_ = false;  // the pipeline's cache answers for host candidates
    return;
  }
  unmoved_plan_.watch = watching_ || probe_countdown_ == 0;
  unmoved_plan_.compare = unmoved_plan_.watch && poses_recorded_ && last_hits_ != LastHits::None;
  poses_recorded_ = false;  // until this frame completes
  if (!unmoved_plan_.compare) return;
  last_key_count_ = uint32_t(last_hit_count_);
  if (last_hits_ == LastHits::Sorted) {
    last_keys_.swap(sorted_hit_keys_);  // this frame sorts into the other buffer
  } else if (last_key_count_) {
    last_keys_.reserve(last_key_count_);
    launch(last_key_count_, 0, keys_of_published, published_hits_.device(), last_key_count_, object_bits_,
           last_keys_.data());
  }
}

void GpuNarrowPhase::review_unmoved(const NarrowTally& t, bool repeats_frame) {
  if (repeats_frame) return;  // the first pass reviewed the frame
  poses_recorded_ = unmoved_plan_.watch;
  if (unmoved_plan_.compare) {
    watching_ = double(t.unmoved) >= unmoved_policy_.min_unmoved_share * double(object_count_);
    if (!watching_) probe_countdown_ = unmoved_policy_.probe_every;
  } else if (unmoved_plan_.watch) {
    watching_ = true;  // recorded: the next frame compares
  } else if (probe_countdown_) {
    --probe_countdown_;
  }
}

NarrowFrame GpuNarrowPhase::predecide(const NarrowFrame& frame, PairSink hits, NarrowTally* tally) {
  rest_.reserve(std::max<uint32_t>(frame.count, 1));
  // Capsules, or polytopes outside the bounded modes: a kernel of their own after the pre-decision.
  const bool shapes = any_capsule_ || (any_polytope_ && !bounded());
  if (shapes) shape_pairs_.reserve(std::max<uint32_t>(frame.count, 1));
  launch(frame.launch_count, 0, predecide_pairs, frame, unmoved_plan_.compare ? moved_.data() : nullptr,
         last_keys_.data(), last_key_count_, object_bits_, analytic_spheres_ ? spheres_.data() : nullptr,
         any_polytope_ ? polytopes_.data() : nullptr, bounded(), hits,
         PairSink{rest_.data(), frame.count, &tally->rest},
         PairSink{shapes ? shape_pairs_.data() : nullptr, shapes ? frame.count : 0, &tally->shapes_left}, tally);
  if (shapes) {
    // Launched for about last frame's count of them; the kernel loops over any beyond it.
    NarrowFrame pairs = frame;
    pairs.pairs = shape_pairs_.data();
    pairs.pending_count = &tally->shapes_left;
    pairs.launch_count = uint32_t(
        std::min<std::size_t>(frame.count, std::max<std::size_t>(last_shapes_left_ + last_shapes_left_ / 4, 1024)));
    launch(pairs.launch_count, 0, decide_shape_pairs, pairs, analytic_spheres_ ? spheres_.data() : nullptr,
           any_polytope_ ? PolytopeTables{polytopes_.data(), polytope_vertices_.data(), polytope_normals_.data(),
                                          polytope_offsets_.data(), polytope_edges_.data()}
                         : PolytopeTables{nullptr, nullptr, nullptr, nullptr, nullptr},
           bounded(), hits);
  }
  NarrowFrame rest = frame;
  rest.pairs = rest_.data();
  if (!takes_pending_count()) {
    rest_count_.reserve(1);
    COLLIDE_CUDA_CHECK(
        cudaMemcpyAsync(rest_count_.data(), &tally->rest, sizeof(unsigned long long), cudaMemcpyDeviceToHost, stream_));
    launches_.add();
    launches_.wait(stream_);
    rest.count = uint32_t(std::min<unsigned long long>(rest_count_[0], frame.count));
    rest.pending_count = nullptr;
    rest.launch_count = rest.count;
    return rest;
  }
  rest.pending_count = &tally->rest;
  rest.launch_count =
      uint32_t(std::min<std::size_t>(frame.count, std::max<std::size_t>(last_rest_ + last_rest_ / 4, 1024)));
  return rest;
}

void GpuNarrowPhase::publish_and_wait() {
  static_assert(kSortedInBlock == kPublishedHits, "the publishing block sorts every hit it publishes");
  download_.begin(stream_);
  publish_frame<<<1, kPublishThreads, 0, stream_>>>(frame_tally(), hits_.data(), object_bits_,
                                                    published_tally_.device(), published_hits_.device(), next_tally());
  COLLIDE_CUDA_CHECK_LAUNCH();
  launches_.add();
  tally_zeroed_[tally_side_ ^ 1u] = true;
  download_.end(stream_);
  launches_.wait(stream_);
}

// Hits leave the kernels in the order their atomics gave them; sorting many of them here costs
// tens of microseconds where the host's sort of a million-object frame's hits costs milliseconds.
// Queued before the frame's wait, with `slots` guessed, the sort and the hits' copy cost no second
// round trip.
void GpuNarrowPhase::publish_sorted_and_wait(std::size_t slots) {
  hit_keys_.reserve(slots);
  sorted_hit_keys_.reserve(slots);
  sorted_hits_.reserve(slots);
  const int end_bit = int(2 * object_bits_);
  launch(slots, 0, pack_hit_keys, frame_tally(), hits_.data(), uint32_t(slots), object_bits_, hit_keys_.data());
  std::size_t bytes = 0;
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortKeys(nullptr, bytes, hit_keys_.data(), sorted_hit_keys_.data(), slots, 0,
                                                    end_bit, stream_));
  sort_temp_.reserve(std::max<std::size_t>(bytes, 1));
  const auto queue_sort = [&] {
    COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortKeys(sort_temp_.data(), bytes, hit_keys_.data(),
                                                      sorted_hit_keys_.data(), slots, 0, end_bit, stream_));
  };
  // CUB decides how many kernels a sort takes (by its bits, and for small sorts by the size: one
  // tile or several); capturing one (without running it) counts them, once a power of two of size.
  const int size_class = int(std::bit_width(slots));
  auto counted = sort_operations_.find(size_class);
  if (counted == sort_operations_.end())
    counted = sort_operations_.emplace(size_class, count_operations(stream_, queue_sort)).first;
  queue_sort();
  launches_.add(counted->second);
  compute_.end(stream_);
  download_.begin(stream_);
  launch(slots, 0, publish_sorted, frame_tally(), sorted_hit_keys_.data(), uint32_t(slots), object_bits_,
         published_tally_.device(), sorted_hits_.device(), next_tally());
  tally_zeroed_[tally_side_ ^ 1u] = true;
  download_.end(stream_);
  launches_.wait(stream_);
}

std::size_t GpuNarrowPhase::sort_ahead_slots(std::size_t room) const {
  const std::size_t last = last_tally_.hits;
  return last > kPublishedHits ? std::min(room, last + last / 4) : 0;
}

void GpuNarrowPhase::run(NarrowFrame frame, std::vector<Pair>& out) {
  if (!frame.pending_count) frame.launch_count = frame.count;
  const std::size_t room = std::max<uint32_t>(frame.count, 1);
  hits_.reserve(room);
  deferred_.reserve(room);
  NarrowTally* const tally = frame_tally();
  const PairSink hits{hits_.data(), frame.count, &tally->hits};
  compute_.begin(stream_);
  // The last frame's publishing zeroed this tally; a frame cut short by an error did not.
  if (!tally_zeroed_[tally_side_]) {
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(tally, 0, sizeof(NarrowTally), stream_));
    launches_.add();
  }
  tally_zeroed_[tally_side_] = false;
  if (unmoved_plan_.watch && !repeat_pass_)
    launch(object_count_, 0, mark_moved, frame.poses, object_count_, unmoved_plan_.compare, seen_poses_.data(),
           moved_.data(), tally);
  if (frame.count) {
    if (unmoved_plan_.compare || analytic_spheres_) frame = predecide(frame, hits, tally);
    if (frame.count) detect(frame, hits, tally, {deferred_.data(), &tally->deferred});
  }
  compute_.end(stream_);
  // A frame of many hits (the last one had) sorts them before its wait.
  std::size_t sorted_slots = sort_ahead_slots(room);
  if (sorted_slots) publish_sorted_and_wait(sorted_slots);
  else publish_and_wait();
  // From here the device has finished the frame's detection: what the host does is on the frame's
  // path, apart from the time it sits in later waits.
  const auto tail_start = std::chrono::steady_clock::now();
  const double waited_before_tail = launches_.wait_seconds;
  if (published_tally_.host()->deferred) {
    settle_deferred(frame, deferred_.data(), uint32_t(published_tally_.host()->deferred), hits, tally);
    compute_.end(stream_);
    publish_and_wait();
    sorted_slots = 0;  // hits were added after that sort
  }
  const NarrowTally t = *published_tally_.host();
  last_tally_ = t;
  const Pair* host_hits = published_hits_.host();
  if (sorted_slots && t.hits <= sorted_slots) {
    host_hits = sorted_hits_.host();
  } else if (sorted_slots || t.hits > kPublishedHits) {  // more than the sort ahead had room for, or not published
    publish_sorted_and_wait(t.hits);
    host_hits = sorted_hits_.host();
  }
  out.assign(host_hits, host_hits + t.hits);
  tally_side_ ^= 1u;
  last_hits_ = host_hits == sorted_hits_.host() ? LastHits::Sorted : LastHits::Published;
  last_hit_count_ = t.hits;
  review_unmoved(t, repeat_pass_);
  if (repeat_pass_) counters_.kept_pairs -= pass_kept_;  // the first pass's answers were partial
  pass_kept_ = t.kept;
  counters_.kept_pairs += t.kept;
  last_rest_ = t.rest;
  last_shapes_left_ = t.shapes_left;
  last_candidates_ = t.pairs_tested + t.kept;
  counters_.box_tests += t.box_tests;
  counters_.triangle_tests += t.triangle_tests;
  counters_.pairs_tested += t.pairs_tested;
  counters_.max_pair_tests = std::max<uint64_t>(counters_.max_pair_tests, t.max_pair_tests);
  // The event times are read when the profile is asked for (last_profile()).
  profile_ = {0,
              0,
              launches_.operations,
              launches_.submissions,
              0,
              stage_seconds_,
              launches_.waits,
              launches_.wait_seconds,
              seconds_since(tail_start) - (launches_.wait_seconds - waited_before_tail),
              download_.end_event()};  // the publishing kernel's, after every path above
}

template <class T>
void DeviceForest<T>::upload(const ObbForest<T>& f) {
  axes_.upload(f.axes.data(), f.axes.size(), nullptr);
  center_.upload(f.center.data(), f.center.size(), nullptr);
  half_.upload(f.half.data(), f.half.size(), nullptr);
  left_.upload(f.left.data(), f.left.size(), nullptr);
  right_.upload(f.right.data(), f.right.size(), nullptr);
  first_.upload(f.first.data(), f.first.size(), nullptr);
  count_.upload(f.count.data(), f.count.size(), nullptr);
  triangles_.upload(f.triangles.data(), f.triangles.size(), nullptr);
  mesh_root_.upload(f.mesh_root.data(), f.mesh_root.size(), nullptr);
  mesh_first_.upload(f.mesh_first.data(), f.mesh_first.size(), nullptr);
  mesh_count_.upload(f.mesh_count.data(), f.mesh_count.size(), nullptr);
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // before the caller's forest goes
}

namespace {

template <class T>
using Task = typename BreadthFirstWalk<T>::Task;

// Level 0: each item's relative frame (kept for every level) and its root pair.
template <class T>
__global__ void bfs_start(NarrowFrame f, ObbForestView<T> forest, const uint32_t* subset, uint32_t count,
                          TreePairFrame<T>* frames, uint32_t* work, unsigned char* settled, Task<T>* tasks) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= count) return;
  const Pair p = f.pairs[subset ? subset[k] : k];
  frames[k] = pair_tree_frame<T>(f, p);
  work[k] = 0;
  settled[k] = 0;
  // An empty mesh has no root: its task is dead from the start.
  tasks[k] = {k, {forest.mesh_root[f.object_mesh[p.i]], forest.mesh_root[f.object_mesh[p.j]]}};
}

template <class T>
__global__ void bfs_level(ObbForestView<T> forest, TriTest test, const TreePairFrame<T>* frames, uint32_t* work,
                          unsigned char* settled, const Task<T>* tasks, uint32_t count, Task<T>* next,
                          unsigned long long* next_count, NarrowTally* tally) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  WalkCounts counts;
  if (k < count) {
    const Task<T> task = tasks[k];
    // A pair is settled at its first hit: the rest of its tasks are dropped.
    if (task.nodes.a >= 0 && task.nodes.b >= 0 && !settled[task.item]) {
      NodePair children[2];
      const StepResult r = walk_step(forest, task.nodes, frames[task.item], test, counts, children);
      atomicAdd(&work[task.item], uint32_t(counts.box_tests + counts.triangle_tests));
      if (r == StepResult::Contact) settled[task.item] = 1;
      if (r == StepResult::Split) {
        const unsigned long long slot = atomicAdd(next_count, 2ULL);
        next[slot] = {task.item, children[0]};
        next[slot + 1] = {task.item, children[1]};
      }
    }
  }
  tally_work(tally, counts.box_tests, counts.triangle_tests, 0, 0);
}

template <class T>
__global__ void bfs_finish(NarrowFrame f, const uint32_t* subset, uint32_t count, const uint32_t* work,
                           const unsigned char* settled, PairSink hits, NarrowTally* tally) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  const bool active = k < count;
  if (active && settled[k]) hits.push(f.pairs[subset ? subset[k] : k]);
  tally_work(tally, 0, 0, active ? work[k] : 0, active ? 1 : 0);
}

}  // namespace

template <class T>
void BreadthFirstWalk<T>::run(const NarrowFrame& frame, const ObbForestView<T>& forest, TriTest test,
                              const uint32_t* subset, uint32_t count, PairSink hits, NarrowTally* tally, unsigned block,
                              cudaStream_t stream, LaunchTally& launches) {
  levels_ = 0;
  if (count == 0) return;
  frames_.reserve(count);
  work_.reserve(count);
  settled_.reserve(count);
  tasks_[0].reserve(count);
  next_count_.reserve(1);
  host_next_count_.reserve(1);
  launch_items(count, block, 0, stream, launches, bfs_start<T>, frame, forest, subset, count, frames_.data(),
               work_.data(), settled_.data(), tasks_[0].data());
  std::size_t tasks = count;
  int current = 0;
  while (tasks > 0) {
    DeviceBuffer<Task>& next = tasks_[1 - current];
    next.reserve(2 * tasks);
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(next_count_.data(), 0, sizeof(unsigned long long), stream));
    launches.add();
    launch_items(tasks, block, 0, stream, launches, bfs_level<T>, forest, test, frames_.data(), work_.data(),
                 settled_.data(), tasks_[current].data(), uint32_t(tasks), next.data(), next_count_.data(), tally);
    COLLIDE_CUDA_CHECK(cudaMemcpyAsync(host_next_count_.data(), next_count_.data(), sizeof(unsigned long long),
                                       cudaMemcpyDeviceToHost, stream));
    launches.add();
    launches.wait(stream);
    tasks = host_next_count_[0];
    if (tasks > 0xffffffffull) throw UnsupportedError("breadth-first walk: over 2^32 tasks in one level");
    current = 1 - current;
    ++levels_;
  }
  launch_items(count, block, 0, stream, launches, bfs_finish<T>, frame, subset, count, work_.data(), settled_.data(),
               hits, tally);
}

template class DeviceForest<float>;
template class DeviceForest<double>;
template class BreadthFirstWalk<float>;
template class BreadthFirstWalk<double>;

}  // namespace collide::gpu
