// narrow `gpu-bfs`: the earlier CUDA port's breadth-first traversal. Every candidate's root pair starts a global
// buffer of (pair, node A, node B) tasks; each kernel tests one level of them and writes the next,
// dropping the tasks of pairs already hit (gpu_narrow_phase.cu, BreadthFirstWalk).
#include <stdexcept>

#include "strategies/gpu_strategies.hpp"
#include "strategies/narrow/gpu_narrow_phase.cuh"

namespace collide {
namespace {

template <class T>
class GpuBfs final : public gpu::GpuTreeNarrow<T> {
 public:
  using gpu::GpuTreeNarrow<T>::GpuTreeNarrow;

 protected:
  void detect(const gpu::NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    // The host reads each level's count: it must know the candidates' count too (its registry
    // entry takes no queued candidates).
    if (frame.pending_count) throw std::logic_error("gpu-bfs was handed queued candidates");
    this->bfs_.run(frame, this->forest_.view(), this->options_.triangle_test, nullptr, frame.count, hits, tally,
                   unsigned(this->options_.block_size), this->stream_, this->launches_);
  }
  bool takes_pending_count() const override { return false; }
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_bfs(const StrategyOptions& options, const OptionValues&) {
  gpu::require_device("gpu-bfs");
  return gpu::make_in_precision<GpuBfs>(options, "obb-tree", /*float_stage=*/false);
}

}  // namespace collide
