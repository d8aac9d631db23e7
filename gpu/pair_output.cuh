#pragma once
// Pairs leave a kernel through a sink: an atomic counter and a buffer. Writes past the capacity
// are not made but still counted, so the host sees the overflow, grows the buffer and runs the
// emitting kernels again: no pair is ever dropped, no buffer is of a silent fixed size.
#include <vector>

#include "collide/scene.hpp"
#include "device_memory.cuh"
#include "frame_graph.cuh"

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

/// A thread's pairs held back and written with one atomic a warp: a million threads pushing one
/// by one would queue on the one counter. Pairs beyond what it holds go to the sink directly.
template <int kHeld = 8>
class WarpBatchedPush {
 public:
  __device__ explicit WarpBatchedPush(PairSink sink) : sink_(sink) {}
  __device__ void operator()(Pair p) {
    if (held_ < kHeld) pairs_[held_++] = p;
    else sink_.push(p);
  }
  /// Every lane of a full warp calls it once, at the end.
  __device__ void flush() {
    const unsigned lane = threadIdx.x & 31;
    unsigned inclusive = held_;
    for (unsigned d = 1; d < 32; d <<= 1) {
      const unsigned below = __shfl_up_sync(0xffffffffu, inclusive, d);
      if (lane >= d) inclusive += below;
    }
    const unsigned total = __shfl_sync(0xffffffffu, inclusive, 31);
    unsigned long long base = 0;
    if (lane == 31 && total) base = atomicAdd(sink_.count, (unsigned long long)total);
    base = __shfl_sync(0xffffffffu, base, 31) + (inclusive - held_);
    for (int q = 0; q < held_; ++q)
      if (base + q < sink_.capacity) sink_.pairs[base + q] = pairs_[q];
  }

 private:
  PairSink sink_;
  Pair pairs_[kHeld];
  int held_ = 0;
};

/// The count into mapped host memory: a kernel node writes it over the bus, where a copy of 8
/// bytes would take a copy engine (a template: defined in a header that several files include).
template <class Count>
__global__ void publish_count(const Count* count, Count* host_count) {
  wait_for_previous_kernel();  // launched as a dependent of the last emitting kernel
  *host_count = *count;
}

class PairOutput {
 public:
  explicit PairOutput(unsigned long long capacity) : host_count_(1) {
    count_.reserve(1);
    grow(capacity ? capacity : 1);
  }

  PairSink sink() const { return {pairs_.data(), capacity_, count_.data()}; }
  /// Changes whenever the buffer moves, so that a graph captured with the old sink is not replayed.
  std::size_t version() const { return version_; }

  /// Queues the reset of the count before the emitting kernels, for an emit again after an
  /// overflow (a frame's own reset is made by its boxes' kernel: DeviceScene::compute_boxes).
  void reset_count(cudaStream_t stream, LaunchTally& tally) {
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(count_.data(), 0, sizeof(unsigned long long), stream));
    tally.add();
  }
  /// Queues the copy of the count to the host after them. The one read back per frame is
  /// inherent: the host must know how many pairs to copy.
  void request_count(cudaStream_t stream, LaunchTally& tally) {
    launch_dependent(1, 1, 0, stream, tally, publish_count<unsigned long long>, count_.data(), host_count_.device());
  }

  /// Once reset_count, the emitting kernels and request_count are queued: waits for the count
  /// (unless `completed`: the host already waited for them another way) and emits again into a
  /// larger buffer (`emit(sink)`) while the pairs did not fit. Returns the count; the pairs are then
  /// in pairs().
  template <class Emit>
  std::size_t settle(Emit&& emit, cudaStream_t stream, LaunchTally& tally, bool completed = false) {
    if (!completed) tally.wait(stream);
    unsigned long long count = host_count_.host()[0];
    while (count > capacity_) {
      grow(count + count / 2);
      ++overflows_;
      reset_count(stream, tally);
      emit(sink());
      request_count(stream, tally);
      tally.wait(stream);
      count = host_count_.host()[0];
    }
    return count;
  }

  /// Copies the first `count` pairs into `out`, the copy timed by `download`.
  void download(std::size_t count, cudaStream_t stream, LaunchTally& tally, EventPair& download,
                std::vector<Pair>& out) {
    host_pairs_.reserve(count);
    download.begin(stream);
    if (count) {
      COLLIDE_CUDA_CHECK(
          cudaMemcpyAsync(host_pairs_.data(), pairs_.data(), count * sizeof(Pair), cudaMemcpyDeviceToHost, stream));
      tally.add();
    }
    download.end(stream);
    tally.wait(stream);
    out.assign(host_pairs_.data(), host_pairs_.data() + count);
  }

  const Pair* pairs() const { return pairs_.data(); }
  unsigned long long capacity() const { return capacity_; }
  /// The count on the device: what the emitting kernels pushed (past the capacity: an overflow).
  const unsigned long long* device_count() const { return count_.data(); }

  /// Times a frame's pairs did not fit and were emitted again.
  std::size_t overflows() const { return overflows_; }

 private:
  void grow(unsigned long long capacity) {
    pairs_.reserve(capacity);
    capacity_ = capacity;
    ++version_;
  }

  DeviceBuffer<Pair> pairs_;
  unsigned long long capacity_ = 0;
  std::size_t version_ = 0;
  DeviceBuffer<unsigned long long> count_;
  MappedBuffer<unsigned long long> host_count_;
  PinnedBuffer<Pair> host_pairs_;
  std::size_t overflows_ = 0;
};

}  // namespace collide::gpu
