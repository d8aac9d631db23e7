// broad `gpu-radix`: each frame, CUB's radix sort of the boxes' sweep keys, then the sweep.
#include "strategies/broad/gpu_broad_phase.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

class GpuRadix final : public gpu::SortedSweep {
 public:
  using SortedSweep::SortedSweep;

 protected:
  void sort(const Aabb* boxes, uint32_t n) override {
    keys_in_object_order(boxes, n);
    radix_sort(n);
  }
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_radix(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-radix");
  return std::make_unique<GpuRadix>(options, sweep_axis_of(values));
}

}  // namespace collide
