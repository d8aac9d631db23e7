// Timed with CUDA events: a bare CUB radix sort of N (uint32 key, uint32 value) pairs, the yardstick
// the broad phase is measured against in the same run (the whole broad phase of a frame should
// stay within a small multiple of it); and a bare upload of N poses, the replayed frame's.
#include <algorithm>
#include <cub/device/device_radix_sort.cuh>
#include <vector>

#include "bench/references.hpp"
#include "collide/random.hpp"
#include "gpu/device_memory.cuh"
#include "gpu/device_pose.hpp"
#include "gpu/frame_graph.cuh"

namespace collide {

struct CubSortReference::State {
  uint32_t n;
  gpu::Stream stream;
  gpu::DeviceBuffer<uint32_t> keys, keys_out, values, values_out;
  gpu::DeviceBuffer<unsigned char> temp;
  std::size_t temp_bytes = 0;
  cudaEvent_t start = nullptr, stop = nullptr;
};

CubSortReference::CubSortReference(uint32_t n) : state_(new State{n, {}, {}, {}, {}, {}, {}}) {
  std::vector<uint32_t> keys(n), values(n);
  for (uint32_t i = 0; i < n; ++i) {
    keys[i] = uint32_t(random_bits(7, 0, i));
    values[i] = i;
  }
  State& s = *state_;
  s.keys.upload(keys.data(), n, s.stream);
  s.values.upload(values.data(), n, s.stream);
  s.keys_out.reserve(n);
  s.values_out.reserve(n);
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, s.temp_bytes, s.keys.data(), s.keys_out.data(),
                                                     s.values.data(), s.values_out.data(), n, 0, 32, s.stream));
  s.temp.reserve(s.temp_bytes);
  COLLIDE_CUDA_CHECK(cudaEventCreate(&s.start));
  COLLIDE_CUDA_CHECK(cudaEventCreate(&s.stop));
  s.stream.synchronize();
}

CubSortReference::~CubSortReference() {
  cudaEventDestroy(state_->start);
  cudaEventDestroy(state_->stop);
}

double CubSortReference::run() {
  State& s = *state_;
  COLLIDE_CUDA_CHECK(cudaEventRecord(s.start, s.stream));
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(s.temp.data(), s.temp_bytes, s.keys.data(), s.keys_out.data(),
                                                     s.values.data(), s.values_out.data(), s.n, 0, 32, s.stream));
  COLLIDE_CUDA_CHECK(cudaEventRecord(s.stop, s.stream));
  COLLIDE_CUDA_CHECK(cudaEventSynchronize(s.stop));
  float ms = 0;
  COLLIDE_CUDA_CHECK(cudaEventElapsedTime(&ms, s.start, s.stop));
  return ms * 1e-3;
}

struct PoseUploadReference::State {
  uint32_t n;
  gpu::Stream stream;
  gpu::PinnedBuffer<gpu::DevicePose> staged;
  gpu::DeviceBuffer<gpu::DevicePose> poses;
  gpu::EventPair timing;
};

PoseUploadReference::PoseUploadReference(uint32_t n) : state_(new State{n, {}, {}, {}, {}}) {
  State& s = *state_;
  s.staged.reserve(n);
  s.poses.reserve(n);
  std::fill_n(s.staged.data(), n, gpu::DevicePose{});  // touched once, as staging would
}

PoseUploadReference::~PoseUploadReference() = default;

std::size_t PoseUploadReference::bytes() const { return std::size_t(state_->n) * sizeof(gpu::DevicePose); }

double PoseUploadReference::run() {
  State& s = *state_;
  s.timing.begin(s.stream);
  s.poses.upload(s.staged.data(), s.n, s.stream);
  s.timing.end(s.stream);
  s.stream.synchronize();
  return s.timing.seconds();
}

}  // namespace collide
