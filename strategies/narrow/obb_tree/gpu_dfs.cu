// narrow `gpu-dfs`: one thread per candidate pair walks both OBB trees depth first, exactly as the
// CPU's obb-tree does (the same walk_trees), on an explicit stack in local memory of a depth the
// policy sets. A pair whose walk fills the stack is deferred whole to the breadth-first walk, so a
// shallow stack costs time, never a wrong answer.
#include "strategies/gpu_strategies.hpp"
#include "strategies/narrow/gpu_narrow_phase.cuh"

namespace collide {
namespace {

using gpu::NarrowFrame;

/// The deepest stack a thread's walk may ask for (`--stack-depth`): its local memory is sized by it.
constexpr int kMaxStackDepth = 64;

class LocalStack {
 public:
  __device__ explicit LocalStack(int depth) : depth_(depth) {}
  __device__ void clear() { top_ = 0; }
  __device__ bool empty() const { return top_ == 0; }
  __device__ bool push(NodePair p) {
    if (top_ == depth_) return false;
    entries_[top_++] = p;
    return true;
  }
  __device__ NodePair pop() { return entries_[--top_]; }

 private:
  NodePair entries_[kMaxStackDepth];
  int top_ = 0;
  int depth_;
};

template <class T>
__global__ void depth_first(NarrowFrame f, ObbForestView<T> forest, TriTest test, int stack_depth, gpu::PairSink hits,
                            gpu::NarrowTally* tally, gpu::DeferSink deferred) {
  gpu::ThreadWork work;
  gpu::for_each_candidate<1>(f, [&](uint32_t k, Pair p) {
    LocalStack stack(stack_depth);
    WalkCounts counts;
    const WalkResult r = walk_trees(forest, f.object_mesh[p.i], f.object_mesh[p.j], gpu::pair_tree_frame<T>(f, p), test,
                                    stack, counts);
    if (r == WalkResult::Contact) hits.push(p);
    if (r == WalkResult::StackFull) deferred.push(k);
    work.add(counts.box_tests, counts.triangle_tests, r != WalkResult::StackFull);
  });
  work.tally(tally);
}

template <class T>
class GpuDfs final : public gpu::GpuTreeNarrow<T> {
 public:
  GpuDfs(const StrategyOptions& options, int stack_depth) : gpu::GpuTreeNarrow<T>(options), stack_depth_(stack_depth) {}

 protected:
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink deferred) override {
    this->launch(frame.launch_count, 0, depth_first<T>, frame, this->forest_.view(), this->options_.triangle_test,
                 stack_depth_, hits, tally, deferred);
  }

 private:
  int stack_depth_;
};

}  // namespace

OptionSchema gpu_stack_options() {
  return {{.name = "stack-depth",
           .help = "gpu-dfs: node pairs its per-thread stack holds (gpu-warp: 16 times as many a warp); a pair that "
                   "fills its stack falls back to the breadth-first walk",
           .default_value = "32",
           .min = 1,
           .max = kMaxStackDepth}};
}

std::unique_ptr<NarrowPhase> make_gpu_dfs(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-dfs");
  return gpu::make_in_precision<GpuDfs>(options, "obb-tree", /*float_stage=*/false, int(values.integer("stack-depth")));
}

}  // namespace collide
