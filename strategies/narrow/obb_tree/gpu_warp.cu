// narrow `gpu-warp`: one warp per candidate pair, for load balance on large trees. The warp keeps
// its node pairs in a shared-memory stack; each round every lane takes one from the top, tests it
// (the same walk_step as every tree strategy), and the lanes that split push their children at
// offsets from a ballot. A vote ends the pair at the first contact. A round takes no more pairs
// than the stack has room for their children, so the stack fills only when one lane alone cannot
// go on; that pair is deferred to the breadth-first walk.
//
// A pair of two meshes of at most `every_pair_up_to` triangles each (--small-meshes every-pair, in
// float and double) is no walk: its lanes share b's triangles and test each against all of a's,
// the leaf test of two leaves holding the whole meshes. A walk of such small trees keeps few lanes
// busy, while gpu-all-triangles' layouts decide the same pairs several times faster. The tests are
// the walk's own leaf tests over every pair: all-triangles' answers, which the walks give too
// (their boxes padded against rounding) on every scene the tests hold them to, extreme ones included.
//
// narrow `gpu-spheres`: the same walk, after a pre-decision that decides each pair of two analytic
// spheres as spheres, and of a capsule and a capsule or a sphere as capsules (gpu_narrow_phase.cu).
// Those pairs are decided in double in float and double (the test costs no more), widened by the
// rounding of their coordinates in conservative; filtered and exact refine what the device reports
// on the host with `spheres`, in exact rationals.
#include "strategies/gpu_strategies.hpp"
#include "strategies/narrow/gpu_narrow_phase.cuh"

namespace collide {
namespace {

using gpu::NarrowFrame;

constexpr unsigned kFullWarp = 0xffffffffu;

/// gpu-warp's tuning: the meshes small enough for every triangle pair, as --narrow auto's choice
/// between gpu-all-triangles and gpu-warp (docs/decisions/auto-strategies.md).
struct GpuWarpPolicy {
  uint32_t every_pair_up_to = 96;
};
constexpr GpuWarpPolicy kGpuWarpPolicy{};

template <class T>
__global__ void warp_walk(NarrowFrame f, ObbForestView<T> forest, TriTest test, uint32_t stack_entries,
                          uint32_t every_pair_up_to, gpu::PairSink hits, gpu::NarrowTally* tally,
                          gpu::DeferSink deferred) {
  extern __shared__ NodePair stacks[];
  const uint32_t lane = threadIdx.x & 31;
  NodePair* stack = stacks + (threadIdx.x >> 5) * stack_entries;
  gpu::ThreadWork work;  // the warp's, on lane 0
  gpu::for_each_candidate<32>(f, [&](uint32_t k, Pair p) {
    const uint32_t mesh_a = f.object_mesh[p.i], mesh_b = f.object_mesh[p.j];
    const int32_t root_a = forest.mesh_root[mesh_a], root_b = forest.mesh_root[mesh_b];
    const uint32_t count_a = forest.mesh_count[mesh_a], count_b = forest.mesh_count[mesh_b];
    WalkCounts counts;
    bool contact = false, full = false;
    if (root_a >= 0 && root_b >= 0 && count_a <= every_pair_up_to && count_b <= every_pair_up_to) {
      const TreePairFrame<T> frame = gpu::pair_tree_frame<T>(f, p);
      const uint32_t run = (count_b + 31) / 32, from = lane * run;
      bool mine = false;
      if (from < count_b)
        mine = first_contact(forest.triangles + forest.mesh_first[mesh_a], count_a,
                             forest.triangles + forest.mesh_first[mesh_b] + from, min(run, count_b - from),
                             frame.b_in_a, test, counts.triangle_tests, frame.triangle_slack);
      contact = __any_sync(kFullWarp, mine);
    } else if (root_a >= 0 && root_b >= 0) {
      const TreePairFrame<T> frame = gpu::pair_tree_frame<T>(f, p);
      if (lane == 0) stack[0] = {root_a, root_b};
      __syncwarp();
      uint32_t top = 1;  // the same on every lane
      while (top > 0) {
        // Children of `take` pairs need 2 * take slots where the pairs were and above: top + take <= entries.
        const uint32_t take = min(min(top, 32u), stack_entries - top);
        if (take == 0) {
          full = true;
          break;
        }
        NodePair mine{};
        if (lane < take) mine = stack[top - take + lane];
        __syncwarp();
        top -= take;
        StepResult r = StepResult::Disjoint;
        NodePair children[2];
        if (lane < take) r = walk_step(forest, mine, frame, test, counts, children);
        if (__any_sync(kFullWarp, r == StepResult::Contact)) {
          contact = true;
          break;
        }
        const unsigned split = __ballot_sync(kFullWarp, r == StepResult::Split);
        if (r == StepResult::Split) {
          const uint32_t at = top + 2 * __popc(split & ((1u << lane) - 1));
          stack[at] = children[0];
          stack[at + 1] = children[1];
        }
        top += 2 * __popc(split);
        __syncwarp();
      }
    }
    // The next pair's root overwrites the stack: every lane's reads of this one come first.
    __syncwarp();
    const unsigned long long boxes = gpu::warp_sum(counts.box_tests), triangles = gpu::warp_sum(counts.triangle_tests);
    if (lane == 0) {
      if (contact) hits.push(p);
      if (full) deferred.push(k);
      work.add(boxes, triangles, !full);
    }
  });
  work.tally(tally);
}

template <class T>
class GpuWarp final : public gpu::GpuTreeNarrow<T> {
 public:
  GpuWarp(const StrategyOptions& options, int stack_depth, bool every_pair, bool analytic_spheres,
          bool every_polytope = false)
      : gpu::GpuTreeNarrow<T>(options), stack_depth_(stack_depth), every_pair_(every_pair) {
    if (analytic_spheres) this->decide_analytic_spheres();
    this->decide_polytopes(every_polytope);
    const std::size_t bytes = shared_bytes();
    // Above 48 KB a block's dynamic shared memory must be asked for; the device says if it has it.
    if (bytes > 48 * 1024)
      COLLIDE_CUDA_CHECK(cudaFuncSetAttribute(warp_walk<T>, cudaFuncAttributeMaxDynamicSharedMemorySize, int(bytes)));
  }

 protected:
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink deferred) override {
    this->launch(std::size_t(frame.launch_count) * 32, shared_bytes(), warp_walk<T>, frame, this->forest_.view(),
                 this->options_.triangle_test, stack_entries(), every_pair_up_to(), hits, tally, deferred);
  }

 private:
  uint32_t stack_entries() const { return 16 * uint32_t(stack_depth_); }
  /// Every triangle pair of meshes this small (0: none) where the walk's tests are not widened
  /// (float and double): the bounded modes' widened boxes and triangles keep obb-tree's answers.
  uint32_t every_pair_up_to() const {
    const Precision p = this->options_.precision;
    return every_pair_ && (p == Precision::Float || p == Precision::Double) ? kGpuWarpPolicy.every_pair_up_to : 0;
  }
  std::size_t shared_bytes() const {
    return std::size_t(this->options_.block_size / 32) * stack_entries() * sizeof(NodePair);
  }

  int stack_depth_;
  bool every_pair_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_warp(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-warp");
  return gpu::make_in_precision<GpuWarp>(options, "obb-tree", /*float_stage=*/false, int(values.integer("stack-depth")),
                                         values.text("small-meshes") == "every-pair", /*analytic_spheres=*/false);
}

std::unique_ptr<NarrowPhase> make_gpu_spheres(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-spheres");
  return gpu::make_in_precision<GpuWarp>(options, "spheres", /*float_stage=*/false, int(values.integer("stack-depth")),
                                         values.text("small-meshes") == "every-pair", /*analytic_spheres=*/true,
                                         values.text("polytopes") == "all");
}

OptionSchema gpu_warp_options() {
  OptionSchema schema = gpu_stack_options();
  schema.push_back({.name = "small-meshes",
                    .help = "gpu-warp and gpu-spheres: a pair of two meshes of at most " +
                            std::to_string(kGpuWarpPolicy.every_pair_up_to) +
                            " triangles each, every-pair (its lanes test every triangle pair, in float and double) "
                            "or walk (the trees, as any pair)",
                    .default_value = "every-pair",
                    .choices = {"every-pair", "walk"}});
  return schema;
}

Policy gpu_warp_policy() { return {{"every_pair_up_to", kGpuWarpPolicy.every_pair_up_to}}; }

OptionSchema gpu_spheres_options() {
  OptionSchema schema = gpu_warp_options();
  // A thread a pair tries every face and edge pair: cheap for boxes, slower than the warp's walk
  // over the triangles for polytopes of tens of faces (docs/decisions/device-polytopes.md).
  schema.push_back({.name = "polytopes",
                    .help = "gpu-spheres: the convex polytopes it decides as polytopes on the device, boxes alone or "
                            "all (in double and float); the others go to the warp's walk over their triangles",
                    .default_value = "boxes",
                    .choices = {"boxes", "all"}});
  return schema;
}

}  // namespace collide
