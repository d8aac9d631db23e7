#pragma once
// Pairs leave a kernel through a sink: an atomic counter and a buffer. Writes past the capacity
// are not made but still counted, so the host sees the overflow, grows the buffer and runs the
// emitting kernels again: no pair is ever dropped, no buffer is of a silent fixed size.
#include <vector>

#include "collide/scene.hpp"
#include "device_memory.cuh"

namespace collide::gpu {

struct PairSink {
  Pair* pairs;
  unsigned long long capacity;
  unsigned long long* count;

  __device__ void push(Pair p) const {
    const unsigned long long slot = atomicAdd(count, 1ULL);
    if (slot < capacity) pairs[slot] = p;
  }
};

class PairOutput {
 public:
  explicit PairOutput(unsigned long long capacity) {
    count_.reserve(1);
    host_count_.reserve(1);
    grow(capacity ? capacity : 1);
  }

  /// Runs `emit(sink)` (kernel launches on `stream`) until its pairs fit, then copies them to `out`.
  /// The one count read back per frame is inherent: the host must know how many pairs to copy.
  template <class Emit>
  void collect(Emit&& emit, cudaStream_t stream, std::vector<Pair>& out) {
    for (;;) {
      COLLIDE_CUDA_CHECK(cudaMemsetAsync(count_.data(), 0, sizeof(unsigned long long), stream));
      emit(PairSink{pairs_.data(), capacity_, count_.data()});
      COLLIDE_CUDA_CHECK(
          cudaMemcpyAsync(host_count_.data(), count_.data(), sizeof(unsigned long long), cudaMemcpyDeviceToHost, stream));
      COLLIDE_CUDA_CHECK(cudaStreamSynchronize(stream));
      const unsigned long long count = host_count_[0];
      if (count <= capacity_) {
        host_pairs_.reserve(count);
        if (count)
          COLLIDE_CUDA_CHECK(
              cudaMemcpyAsync(host_pairs_.data(), pairs_.data(), count * sizeof(Pair), cudaMemcpyDeviceToHost, stream));
        COLLIDE_CUDA_CHECK(cudaStreamSynchronize(stream));
        out.assign(host_pairs_.data(), host_pairs_.data() + count);
        return;
      }
      grow(count + count / 2);
      ++overflows_;
    }
  }

  /// Times a frame's pairs did not fit and were emitted again.
  std::size_t overflows() const { return overflows_; }

 private:
  void grow(unsigned long long capacity) {
    pairs_.reserve(capacity);
    capacity_ = capacity;
  }

  DeviceBuffer<Pair> pairs_;
  unsigned long long capacity_ = 0;
  DeviceBuffer<unsigned long long> count_;
  PinnedBuffer<unsigned long long> host_count_;
  PinnedBuffer<Pair> host_pairs_;
  std::size_t overflows_ = 0;
};

}  // namespace collide::gpu
