#pragma once
// The GPU side of the narrow phase. Candidates come straight from a GPU broad phase's device
// memory, with its poses, or from the host (after a CPU broad phase: pairs and poses go up first).
// Kernels push colliding pairs into a sink as large as the candidates, so it cannot overflow. A
// strategy with a bounded stack defers the pairs that fill it, and the breadth-first walk, whose
// buffers grow, settles them: no pair is ever decided wrongly for lack of room.
#include <algorithm>
#include <map>
#include <memory>
#include <optional>
#include <type_traits>

#include "collide/convex.hpp"
#include "gpu/pair_output.cuh"
#include "strategies/broad/device_scene.cuh"
#include "strategies/narrow/obb_tree/tree.hpp"
#include "strategies/narrow/unmoved_policy.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/registry.hpp"

namespace collide::gpu {

/// What a narrow kernel reads of a frame.
struct NarrowFrame {
  const Pair* pairs;
  /// The candidates; where pending_count is set, the most there can be (the pair buffer's size).
  uint32_t count;
  const DevicePose* poses;
  const uint32_t* object_mesh;
  /// Each mesh's largest absolute coordinate, in the bounded modes (the tests widened by the pair's
  /// error bound); null otherwise.
  const double* mesh_radius;
  /// A chained frame's candidate count, on the device, written by the broad phase's kernels ahead
  /// on the stream (null: `count` is the count).
  const unsigned long long* pending_count = nullptr;
  /// How many candidates the launch is sized for: `count`, or where the count is pending a guess
  /// from the previous frame. Kernels loop over any beyond it: a bad guess costs time, not pairs.
  uint32_t launch_count = 0;

  __device__ uint32_t candidates() const {
    return pending_count ? uint32_t(min(*pending_count, (unsigned long long)count)) : count;
  }
};

/// The frame's counters on the device: reset before its kernels, read back in one copy after them.
struct NarrowTally {
  unsigned long long hits;      ///< colliding pairs pushed into the sink
  unsigned long long deferred;  ///< pairs left to the breadth-first walk
  unsigned long long box_tests, triangle_tests, pairs_tested, max_pair_tests;
  unsigned long long listed_work;  ///< gpu-all-triangles, listed: the triangle pairs the frame wanted listed
  unsigned long long unmoved;      ///< --static: objects whose poses are bit-identical to the last frame's
  unsigned long long kept;         ///< --static: candidates of two unmoved objects answered as last frame
  unsigned long long rest;         ///< candidates left to the strategy's kernels after the pre-decision
  unsigned long long shapes_left;  ///< gpu-spheres: capsule and polytope pairs the pre-decision left to their kernel
};

/// A mesh's analytic sphere or capsule on the device (gpu-spheres); radius 0 where the mesh is
/// neither, half_length 0 for a sphere (a capsule's segment runs center -+ (0, half_length, 0)).
struct DeviceSphere {
  Vec3<double> center;
  double radius;
  double half_length;
};

/// A mesh's convex polytope on the device (gpu-spheres: analytic polytopes, and boxes as the
/// polytopes they are): its spans in the PolytopeTables' arrays; face_count 0 where the mesh is none.
struct DevicePolytope {
  uint32_t first_vertex, vertex_count, first_face, face_count, first_edge, edge_count;
  Vec3<double> center;
  double radius;
  /// A box's polytope: a pair of it and another polytope is decided in the other's frame, as `shapes` does.
  uint32_t box;
};

/// Every polytope's arrays, one after another; polytopes null where the scene has none.
struct PolytopeTables {
  const DevicePolytope* polytopes;  ///< one a mesh
  const Vec3<double>* vertices;
  const Vec3<double>* normals;
  const double* offsets;
  const ConvexPolytope::Edge* edges;
};

/// Indices of the candidates a bounded walk could not decide; as large as the candidates.
struct DeferSink {
  uint32_t* items;
  unsigned long long* count;
  __device__ void push(uint32_t k) const { items[atomicAdd(count, 1ULL)] = k; }
};

__device__ __forceinline__ unsigned long long warp_sum(unsigned long long v) {
  for (int offset = 16; offset > 0; offset >>= 1) v += __shfl_down_sync(0xffffffffu, v, offset);
  return v;
}

__device__ __forceinline__ unsigned long long warp_max(unsigned long long v) {
  for (int offset = 16; offset > 0; offset >>= 1) v = max(v, __shfl_down_sync(0xffffffffu, v, offset));
  return v;
}

/// Adds each lane's work: tests done, pairs decided, and the most tests one of them took. Every
/// lane of a full warp calls it (a lane with nothing adds zeros): one atomic a warp.
__device__ __forceinline__ void tally_work(NarrowTally* tally, unsigned long long boxes, unsigned long long triangles,
                                           unsigned long long most_pair_work, unsigned long long pairs_decided) {
  const unsigned long long b = warp_sum(boxes), t = warp_sum(triangles);
  const unsigned long long pairs = warp_sum(pairs_decided), most = warp_max(most_pair_work);
  if ((threadIdx.x & 31) == 0) {
    if (b) atomicAdd(&tally->box_tests, b);
    if (t) atomicAdd(&tally->triangle_tests, t);
    if (pairs) atomicAdd(&tally->pairs_tested, pairs);
    if (most) atomicMax(&tally->max_pair_tests, most);
  }
}

/// Calls visit(k, pair) for each candidate a grid-stride loop gives this thread (kLanes 1) or this
/// warp (kLanes 32: every lane gets the same k, so the warp may vote inside `visit`).
template <uint32_t kLanes, class Visit>
__device__ __forceinline__ void for_each_candidate(const NarrowFrame& f, Visit&& visit) {
  const uint32_t n = f.candidates(), stride = gridDim.x * blockDim.x / kLanes;
  for (uint32_t k = (blockIdx.x * blockDim.x + threadIdx.x) / kLanes; k < n; k += stride) visit(k, f.pairs[k]);
}

/// A thread's work over the candidates a grid-stride loop gave it, for tally_work.
struct ThreadWork {
  unsigned long long boxes = 0, triangles = 0, most = 0, decided = 0;
  __device__ void add(unsigned long long pair_boxes, unsigned long long pair_triangles, bool pair_decided) {
    boxes += pair_boxes;
    triangles += pair_triangles;
    if (pair_decided) {
      most = max(most, pair_boxes + pair_triangles);
      ++decided;
    }
  }
  __device__ void tally(NarrowTally* t) const { tally_work(t, boxes, triangles, most, decided); }
};

/// The frame's relative pose in a kernel: the same double arithmetic as the host's.
__device__ __forceinline__ Affine<double> pair_relative_affine(const NarrowFrame& f, Pair p) {
  return relative_affine(f.poses[p.i].affine, f.poses[p.i].scale, f.poses[p.j].affine);
}
template <class T>
__device__ __forceinline__ TreePairFrame<T> pair_tree_frame(const NarrowFrame& f, Pair p) {
  const DevicePose& a = f.poses[p.i];
  const DevicePose& b = f.poses[p.j];
  // The box slack is derived for double only: tree walks run the bounded modes in double.
  if constexpr (std::is_same_v<T, double>)
    if (f.mesh_radius)
      return bounded_tree_pair_frame<T>(a.affine, a.scale, b.affine, b.scale, f.mesh_radius[f.object_mesh[p.i]],
                                        f.mesh_radius[f.object_mesh[p.j]]);
  return tree_pair_frame<T>(a.affine, a.scale, b.affine, b.scale);
}
/// The conservative triangle test's slack for a pair tested in T (bounded modes), or 0.
template <class T>
__device__ __forceinline__ double pair_triangle_slack(const NarrowFrame& f, Pair p) {
  if (!f.mesh_radius) return 0.0;
  const DevicePose& a = f.poses[p.i];
  const PairErrorBound e = pair_error_bound(a.affine, a.scale, f.poses[p.j].affine, f.mesh_radius[f.object_mesh[p.i]],
                                            f.mesh_radius[f.object_mesh[p.j]]);
  return std::is_same_v<T, float> ? conservative_slack_float(e) : conservative_slack(e);
}

class GpuNarrowPhase : public NarrowPhase {
 public:
  explicit GpuNarrowPhase(const StrategyOptions& options);
  void prepare(const SceneGeometry& geometry) final;
  using NarrowPhase::collide;
  /// Candidates on the host (uploaded with their poses first) or on the device, queued or not:
  /// the hits come back sorted by the device (run()).
  void collide(const Candidates& candidates, std::vector<Pair>& out) final;
  NarrowCounters counters() const final { return counters_; }
  /// Reads the frame's timing events here, not as the frame ends: a caller that does not ask
  /// (a frame timed without its profile) does not wait on the queries.
  std::optional<DeviceProfile> last_profile() const final;
  /// Decides pairs of two analytic spheres (SceneGeometry::shapes) as spheres, before the
  /// strategy's kernels see the rest (gpu-spheres); call before prepare().
  void decide_analytic_spheres() { analytic_spheres_ = true; }
  /// With decide_analytic_spheres: which convex polytopes gpu-spheres decides as polytopes, boxes
  /// alone or every one (the others go to the strategy's kernels on their triangles, which are the
  /// polytopes exactly); call before prepare().
  void decide_polytopes(bool every_polytope) { every_polytope_ = every_polytope; }

 protected:
  /// Uploads what the strategy needs of the meshes, once.
  virtual void prepare_meshes(const SceneGeometry& geometry) = 0;
  /// Queues the kernels deciding every pair of `frame` (count > 0; launched for launch_count,
  /// looping over frame.candidates()): hits into `hits`, work into `tally`, undecided pairs into
  /// `deferred`.
  virtual void detect(const NarrowFrame& frame, PairSink hits, NarrowTally* tally, DeferSink deferred) = 0;
  /// Whether detect() takes a frame whose candidate count is pending on the device (every strategy
  /// but the breadth-first walk, whose host reads each level's count): where not, the
  /// pre-decision's count of the pairs left comes to the host first (a wait).
  virtual bool takes_pending_count() const { return true; }
  /// Queues the decision of `count` deferred pairs (indices into frame.pairs); called only where
  /// detect deferred some, after its kernels finished.
  virtual void settle_deferred(const NarrowFrame& frame, const uint32_t* deferred, uint32_t count, PairSink hits,
                               NarrowTally* tally);

  template <class... Params, class... Args>
  void launch(std::size_t threads, std::size_t shared, void (*kernel)(Params...), Args&&... args) {
    launch_items(threads, unsigned(options_.block_size), shared, stream_, launches_, kernel,
                 std::forward<Args>(args)...);
  }

  /// The last frame's tally, as published (zeros before the first frame).
  const NarrowTally& last_tally() const { return last_tally_; }

  StrategyOptions options_;
  Stream own_stream_;
  /// Where the frame's work goes: the phase's own stream, or the broad phase's where it queued
  /// the candidates there (Handoff::Queued).
  cudaStream_t stream_ = own_stream_;
  LaunchTally launches_;

 private:
  /// Frames of up to this many hits bring them back with their tally, in one round trip, sorted
  /// by the publishing kernel's block; more are sorted by CUB on the device.
  static constexpr std::size_t kPublishedHits = 4096;

  /// The conservative mode, and the device's part of filtered and exact: tests widened by bounds.
  bool bounded() const { return options_.precision != Precision::Float && options_.precision != Precision::Double; }

  /// Candidates and poses on the host: staged, uploaded, then decided.
  void collide_from_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out);
  /// Candidates a GPU broad phase left on the device, with their count or queued behind its work.
  void collide_on_device(const Candidates& candidates, std::vector<Pair>& out);
  void run(NarrowFrame frame, std::vector<Pair>& out);
  /// Queues the copy of the tally and, up to kPublishedHits of them, the sorted hits into mapped
  /// host memory (one kernel: the hits' count is on the device), then waits: one round trip.
  void publish_and_wait();
  /// Queues the sort of the first `slots` of hits_ (those past the frame's count sort last) and
  /// the copy of the tally and, where they all fit `slots`, the sorted hits into sorted_hits_,
  /// then waits: one round trip however many hits, the host's guess of `slots` permitting.
  void publish_sorted_and_wait(std::size_t slots);
  /// The previous frame's hits and a quarter more, where it had too many for the publishing
  /// block (frames change little); 0 otherwise.
  std::size_t sort_ahead_slots(std::size_t room) const;
  /// Plans the frame's look for unmoved objects (--static on the device) and, where it compares,
  /// queues the previous frame's sorted hits into last_keys_; a frame again (after the broad
  /// phase's overflow) keeps the plan, the marks and the keys of its first pass.
  void plan_unmoved(bool on_device, bool repeats_frame);
  /// After a frame's pass: whether the next frame watches, from what this one found.
  void review_unmoved(const NarrowTally& t, bool repeats_frame);
  /// Queues the pre-decision: pairs of two unmoved objects answered from last frame's hits,
  /// pairs of two analytic spheres decided as spheres, pairs of capsules and of polytopes as such
  /// (a kernel of their own); the others into rest_, the frame the strategy's kernels then see.
  NarrowFrame predecide(const NarrowFrame& frame, PairSink hits, NarrowTally* tally);

  /// Uploads the polytopes of the meshes that are analytic convex polytopes or boxes, where any is.
  void prepare_polytopes(const SceneGeometry& geometry);

  bool analytic_spheres_ = false;
  bool every_polytope_ = false;
  DeviceBuffer<DeviceSphere> spheres_;  // one a mesh, where analytic_spheres_
  bool any_capsule_ = false;            // a mesh among them is a capsule
  bool any_polytope_ = false;
  DeviceBuffer<DevicePolytope> polytopes_;  // one a mesh, where any_polytope_
  DeviceBuffer<Vec3<double>> polytope_vertices_, polytope_normals_;
  DeviceBuffer<double> polytope_offsets_;
  DeviceBuffer<ConvexPolytope::Edge> polytope_edges_;
  DeviceBuffer<Pair> rest_;
  PinnedBuffer<unsigned long long> rest_count_;  // for strategies that take no pending count
  std::size_t last_rest_ = 0;
  DeviceBuffer<Pair> shape_pairs_;  // the pre-decision's pairs of capsules and of polytopes
  std::size_t last_shapes_left_ = 0;
  // --static on the device (the pipeline's cache answers where the candidates come to the host).
  UnmovedPolicy unmoved_policy_;
  uint32_t object_count_ = 0;
  DeviceBuffer<DevicePose> seen_poses_;         // each object's pose when last recorded
  DeviceBuffer<uint8_t> moved_;                 // this frame's marks: pose differs from the recorded one
  DeviceBuffer<unsigned long long> last_keys_;  // the previous frame's hits, sorted, as hit keys
  struct UnmovedPlan {
    bool watch = false;    // marks the objects and records their poses this frame
    bool compare = false;  // ... against the previous frame's, whose hits are in last_keys_
  } unmoved_plan_;
  bool watching_ = false;         // the last comparison found enough unmoved objects
  uint32_t probe_countdown_ = 0;  // frames until the watch starts again
  bool poses_recorded_ = false;   // the previous frame recorded every pose
  enum class LastHits : uint8_t { None, Published, Sorted } last_hits_ = LastHits::None;
  uint64_t last_hit_count_ = 0;
  uint32_t last_key_count_ = 0;
  bool repeat_pass_ = false;  // this pass decides the frame's candidates again (Candidates::repeats_frame)
  uint64_t pass_kept_ = 0;    // the last pass's --static answers

  std::optional<DevicePoses> poses_;  // where candidates come from the host
  DeviceBuffer<uint32_t> object_mesh_;
  DeviceBuffer<double> mesh_radius_;  // bounded modes only
  PinnedBuffer<Pair> staged_pairs_;
  DeviceBuffer<Pair> uploaded_pairs_, hits_;
  DeviceBuffer<unsigned long long> hit_keys_, sorted_hit_keys_;  // (i, j) packed into 2 x object_bits_ bits
  DeviceBuffer<unsigned char> sort_temp_;
  std::map<int, std::size_t> sort_operations_;  // CUB's operations for a sort, by the bit width of its size
  DeviceBuffer<uint32_t> deferred_;
  /// Two tallies, a frame's and the next's: the publishing kernels zero the next one, which saves
  /// a memset node a frame. `tally_zeroed_`: what the host has queued (a publishing, or the zeroing
  /// at construction) leaves that tally zero.
  DeviceBuffer<NarrowTally> tally_;
  uint32_t tally_side_ = 0;
  bool tally_zeroed_[2] = {true, true};
  NarrowTally* frame_tally() { return tally_.data() + tally_side_; }
  NarrowTally* next_tally() { return tally_.data() + (tally_side_ ^ 1u); }
  MappedBuffer<NarrowTally> published_tally_{1};
  MappedBuffer<Pair> published_hits_;
  MappedBuffer<Pair> sorted_hits_;   // frames of more hits than published_hits_ holds
  std::size_t last_candidates_ = 0;  // the size of the previous frame, for a pending frame's launch
  uint32_t object_bits_ = 1;         // bits of an object's index: a published hit's sort key has twice as many
  EventPair upload_, compute_, download_;
  double stage_seconds_ = 0;
  NarrowCounters counters_;
  DeviceProfile profile_;
  NarrowTally last_tally_{};
};

/// Every mesh's OBB tree on the device, in precision T (structure of arrays), uploaded once.
template <class T>
class DeviceForest {
 public:
  void upload(const ObbForest<T>& forest);
  ObbForestView<T> view() const {
    return {axes_.data(),  center_.data(),    half_.data(),      left_.data(),       right_.data(),     first_.data(),
            count_.data(), triangles_.data(), mesh_root_.data(), mesh_first_.data(), mesh_count_.data()};
  }

 private:
  DeviceBuffer<Mat3<T>> axes_;
  DeviceBuffer<Vec3<T>> center_, half_;
  DeviceBuffer<int32_t> left_, right_;
  DeviceBuffer<uint32_t> first_, count_;
  DeviceBuffer<Triangle<T>> triangles_;
  DeviceBuffer<int32_t> mesh_root_;
  DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
};

/// The breadth-first walk (gpu-bfs, and the fallback of the bounded walks): a buffer of
/// (pair, node A, node B) tasks, one tree level per kernel. The next level's buffer is sized from
/// the current level's task count before the launch (a task makes at most two), so it never
/// overflows; the host reads each level's count, the round trip the earlier CUDA port's design costs.
template <class T>
class BreadthFirstWalk {
 public:
  /// Queues the decision of frame.pairs[subset[k]] for k < count (subset null: frame.pairs[k]),
  /// synchronizing once a level.
  void run(const NarrowFrame& frame, const ObbForestView<T>& forest, TriTest test, const uint32_t* subset,
           uint32_t count, PairSink hits, NarrowTally* tally, unsigned block, cudaStream_t stream,
           LaunchTally& launches);
  /// Levels the last run took.
  std::size_t levels() const { return levels_; }

  struct Task {
    uint32_t item;
    NodePair nodes;
  };

 private:
  DeviceBuffer<TreePairFrame<T>> frames_;
  DeviceBuffer<uint32_t> work_;
  DeviceBuffer<unsigned char> settled_;
  DeviceBuffer<Task> tasks_[2];
  DeviceBuffer<unsigned long long> next_count_;
  PinnedBuffer<unsigned long long> host_next_count_;
  std::size_t levels_ = 0;
};

/// Strategies walking OBB trees: the forest in precision T, and the breadth-first walk for the
/// pairs a bounded stack defers.
template <class T>
class GpuTreeNarrow : public GpuNarrowPhase {
 public:
  using GpuNarrowPhase::GpuNarrowPhase;

 protected:
  void prepare_meshes(const SceneGeometry& geometry) final { forest_.upload(build_forest<T>(geometry.meshes)); }
  void settle_deferred(const NarrowFrame& frame, const uint32_t* deferred, uint32_t count, PairSink hits,
                       NarrowTally* tally) final {
    bfs_.run(frame, forest_.view(), options_.triangle_test, deferred, count, hits, tally, unsigned(options_.block_size),
             stream_, launches_);
  }

  DeviceForest<T> forest_;
  BreadthFirstWalk<T> bfs_;
};

/// The filtered and exact modes of a GPU strategy: its conservative walk on the device decides
/// every pair it proves apart; a CPU strategy's filtered mode (exact predicates on what its own
/// bound cannot prove apart) decides the pairs the device reports. The answers are the oracle's.
class DeviceThenHost final : public NarrowPhase {
 public:
  DeviceThenHost(std::unique_ptr<NarrowPhase> device, std::unique_ptr<NarrowPhase> host)
      : device_(std::move(device)), host_(std::move(host)) {}
  void prepare(const SceneGeometry& geometry) override {
    device_->prepare(geometry);
    host_->prepare(geometry);
  }
  using NarrowPhase::collide;
  void collide(const Candidates& candidates, std::vector<Pair>& out) override {
    device_->collide(candidates, undecided_);
    host_->collide(candidates.host_poses, undecided_, out);
    // A GPU strategy's pairs come sorted (its registry entry says so); the host's decide the
    // undecided in the order its kinds of pair come (`spheres`: shapes, then meshes).
    if (!std::is_sorted(out.begin(), out.end())) std::sort(out.begin(), out.end());
  }
  /// The device's work; escalated_tests are the host's exact predicate calls.
  NarrowCounters counters() const override {
    NarrowCounters c = device_->counters();
    c.escalated_tests = host_->counters().escalated_tests;
    return c;
  }
  std::optional<DeviceProfile> last_profile() const override { return device_->last_profile(); }

 private:
  std::unique_ptr<NarrowPhase> device_, host_;
  std::vector<Pair> undecided_;
};

/// A narrow strategy in the options' precision: float or double; conservative in double with
/// widened tests; filtered and exact as the conservative walk then `host_narrow`'s filtered mode
/// on the host (the CPU strategy computing what this one does: obb-tree or all-triangles). With
/// `float_stage`, the device's part of filtered and exact computes in float with float's bound
/// (about twice the double rate on the GPUs measured); the host's filtered mode then refines in double.
/// `own` (the strategy's own resolved options, if any) goes to its constructor after `options`.
template <template <class> class Strategy, class... Own>
std::unique_ptr<NarrowPhase> make_in_precision(const StrategyOptions& options, const std::string& host_narrow,
                                               bool float_stage, const Own&... own) {
  switch (options.precision) {
    case Precision::Float: return std::make_unique<Strategy<float>>(options, own...);
    case Precision::Double:
    case Precision::Conservative: return std::make_unique<Strategy<double>>(options, own...);
    case Precision::Filtered:
    case Precision::Exact: {
      StrategyOptions host = options;
      host.precision = Precision::Filtered;
      std::unique_ptr<NarrowPhase> device;
      if (float_stage) device = std::make_unique<Strategy<float>>(options, own...);
      else device = std::make_unique<Strategy<double>>(options, own...);
      return std::make_unique<DeviceThenHost>(std::move(device), find_narrow(host_narrow).make(host));
    }
  }
  throw UnsupportedError("unknown precision");
}

}  // namespace collide::gpu
