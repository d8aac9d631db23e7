// narrow `gpu-bfs`: the earlier CUDA port's breadth-first traversal. Every candidate's root pair starts a global
// buffer of (pair, node A, node B) tasks; each kernel tests one level of them and writes the next,
// dropping the tasks of pairs already hit (gpu/gpu_narrow_phase.cu, BreadthFirstWalk).
#include "strategies/narrow/gpu_narrow_phase.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

template <class T>
class GpuBfs final : public gpu::GpuTreeNarrow<T> {
 public:
  using gpu::GpuTreeNarrow<T>::GpuTreeNarrow;
  /// The host reads each level's count: it must know the candidates' count too.
  bool takes_pending_pairs() const override { return false; }

 protected:
  void detect(const gpu::NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    this->bfs_.run(frame, this->forest_.view(), this->options_.triangle_test, nullptr, frame.count, hits, tally,
                   unsigned(this->options_.block_size), this->stream_, this->launches_);
  }
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_bfs(const StrategyOptions& options) {
  gpu::require_device("gpu-bfs");
  return gpu::make_in_precision<GpuBfs>(options, "obb-tree");
}

}  // namespace collide
