// broad `gpu-odd-even`: the earlier CUDA port's parallel bubble sort. The order of the previous frame is kept
// (objects rarely pass each other) and repaired by odd-even transposition passes until a pair of
// passes swaps nothing. Passes run in batches; each checks a device flag first and returns at once
// once the order is repaired, so the host looks at the flag once a batch, never once a pass. The
// first frame has no previous order: it is sorted by CUB's radix sort.
#include <algorithm>

#include "strategies/broad/gpu_broad_phase.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

// state[0]: the order is repaired; state[1]: a swap happened in the current pair of passes;
// state[2]: passes run this frame.
__global__ void transposition_pass(uint32_t* keys, uint32_t* ids, uint32_t n, uint32_t parity, unsigned* state) {
  if (state[0]) return;
  const uint32_t k = 2 * (blockIdx.x * blockDim.x + threadIdx.x) + parity;
  if (k + 1 >= n) return;
  const uint32_t a = keys[k], b = keys[k + 1];
  if (b < a) {
    keys[k] = b;
    keys[k + 1] = a;
    const uint32_t t = ids[k];
    ids[k] = ids[k + 1];
    ids[k + 1] = t;
    state[1] = 1;
  }
}

__global__ void close_pass_pair(unsigned* state) {
  if (state[0]) return;
  state[2] += 2;
  if (!state[1]) state[0] = 1;
  state[1] = 0;
}

class GpuOddEven final : public gpu::SortedSweep {
 public:
  using SortedSweep::SortedSweep;

 protected:
  void restart(uint32_t objects) override {
    SortedSweep::restart(objects);
    state_.reserve(3);
    host_state_.reserve(3);
    host_state_[2] = 0;
    sorted_once_ = false;
    batch_ = 4;
  }

  void sort(const Aabb* boxes, uint32_t n) override {
    if (!sorted_once_) {
      keys_in_object_order(boxes, n);
      radix_sort(n);
      sorted_once_ = true;
      passes_ = 0;
      return;
    }
    keys_in_previous_order(boxes, n);
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(state_.data(), 0, 3 * sizeof(unsigned), stream_));
    tally_.add();
    const int block = options_.block_size;
    const uint32_t pairs = (n + 1) / 2, blocks = gpu::blocks_for(pairs, unsigned(block));
    for (;;) {
      for (int b = 0; b < batch_; ++b) {
        transposition_pass<<<blocks, block, 0, stream_>>>(keys_.data(), ids_.data(), n, 0, state_.data());
        transposition_pass<<<blocks, block, 0, stream_>>>(keys_.data(), ids_.data(), n, 1, state_.data());
        close_pass_pair<<<1, 1, 0, stream_>>>(state_.data());
      }
      COLLIDE_CUDA_CHECK_LAUNCH();
      COLLIDE_CUDA_CHECK(
          cudaMemcpyAsync(host_state_.data(), state_.data(), 3 * sizeof(unsigned), cudaMemcpyDeviceToHost, stream_));
      tally_.add(3 * std::size_t(batch_) + 1);
      tally_.wait(stream_);
      if (host_state_[0]) break;
      batch_ = std::min(batch_ * 2, 1 << 14);  // far from sorted: fewer checks
    }
    // Next frame's batch: what this one needed, plus one pair to see that nothing swaps.
    batch_ = std::max<int>(2, int(host_state_[2] / 2) + 1);
    passes_ = host_state_[2];
  }
  // The host reads the flag between batches of passes.
  bool frame_capturable() const override { return false; }
  std::size_t sort_passes() const override { return passes_; }

 private:
  gpu::DeviceBuffer<unsigned> state_;
  gpu::PinnedBuffer<unsigned> host_state_;
  bool sorted_once_ = false;
  int batch_ = 4;
  unsigned passes_ = 0;
};

}  // namespace

std::unique_ptr<BroadPhase> make_gpu_odd_even(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-odd-even");
  // A kept order needs a kept axis: x unless one is given, as the earlier CUDA port did.
  const int axis = sweep_axis_of(values);
  return std::make_unique<GpuOddEven>(options, axis < 0 ? 0 : axis);
}

}  // namespace collide
