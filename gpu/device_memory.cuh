#pragma once
// Grow-only device and pinned host buffers. Unlike thrust's vectors they never initialize or copy
// on growth: each frame overwrites them, and a resize must not cost a kernel launch. And the
// coalesced copies of a block's structs into and out of shared memory.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <utility>

#include <cooperative_groups.h>
#include <cooperative_groups/memcpy_async.h>
#include <cuda/barrier>  // cuda::aligned_size_t

#include "collide/error.hpp"
#include "gpu/cuda_check.hpp"

namespace collide::gpu {

/// Copies `count` structs between global and shared memory a word a thread: consecutive threads
/// touch consecutive words, so that each warp's access is coalesced (a struct a thread, at a stride
/// of its size, touches a sector a lane, and its partial writes cost the L2 several times over).
/// For the way out of shared memory: stores do not wait for one another.
template <class T>
__device__ void copy_words(const T* from, T* to, uint32_t count) {
  static_assert(sizeof(T) % sizeof(unsigned long long) == 0 && alignof(T) >= alignof(unsigned long long));
  const auto* src = reinterpret_cast<const unsigned long long*>(from);
  auto* dst = reinterpret_cast<unsigned long long*>(to);
  for (uint32_t w = threadIdx.x; w < count * (sizeof(T) / sizeof(unsigned long long)); w += blockDim.x) dst[w] = src[w];
}

/// Starts bringing `count` structs from global into shared memory (`to`, 16-byte aligned), the
/// whole block; finish_load_to_shared waits for them (a barrier of the block), so that a block
/// may work between the two. Asynchronous copies (cp.async) go straight to shared memory, all in
/// flight at once: copy_words' loop of a load and a store waits out the memory's latency once a
/// word, and holding the words in registers instead takes a kernel past the registers a block of
/// 1,024 threads may use (docs/decisions/box-kernel.md). A source off 16 bytes takes copy_words
/// (done before the wait).
template <class T>
__device__ void start_load_to_shared(const T* from, T* to, uint32_t count) {
  static_assert(sizeof(T) % 16 == 0, "whole 16-byte copies");
  namespace cg = cooperative_groups;
  if (reinterpret_cast<uintptr_t>(from) % 16 == 0)
    cg::memcpy_async(cg::this_thread_block(), static_cast<void*>(to), static_cast<const void*>(from),
                     cuda::aligned_size_t<16>(std::size_t(count) * sizeof(T)));
  else copy_words(from, to, count);
}

/// Waits for every load the block started, and for the whole block.
__device__ inline void finish_load_to_shared() { cooperative_groups::wait(cooperative_groups::this_thread_block()); }

/// Both at once.
template <class T>
__device__ void load_to_shared(const T* from, T* to, uint32_t count) {
  start_load_to_shared(from, to, count);
  finish_load_to_shared();
}

template <class T>
class DeviceBuffer {
 public:
  DeviceBuffer() = default;
  explicit DeviceBuffer(std::size_t n) { reserve(n); }
  DeviceBuffer(const DeviceBuffer&) = delete;
  DeviceBuffer& operator=(const DeviceBuffer&) = delete;
  DeviceBuffer(DeviceBuffer&& o) noexcept { swap(o); }
  DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
    swap(o);
    return *this;
  }
  ~DeviceBuffer() { cudaFree(data_); }

  /// Makes room for n elements; the contents are not kept when it grows.
  void reserve(std::size_t n) {
    if (n <= capacity_) return;
    cudaFree(data_);
    data_ = nullptr;
    capacity_ = 0;
    COLLIDE_CUDA_CHECK(cudaMalloc(&data_, n * sizeof(T)));
    capacity_ = n;
  }
  void upload(const T* host, std::size_t n, cudaStream_t stream) {
    reserve(n);
    if (n) COLLIDE_CUDA_CHECK(cudaMemcpyAsync(data_, host, n * sizeof(T), cudaMemcpyHostToDevice, stream));
  }
  T* data() const { return data_; }
  std::size_t capacity() const { return capacity_; }
  void swap(DeviceBuffer& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(capacity_, o.capacity_);
  }

 private:
  T* data_ = nullptr;
  std::size_t capacity_ = 0;
};

/// Page-locked host memory: transfers from it are asynchronous and run at full bus speed.
template <class T>
class PinnedBuffer {
 public:
  PinnedBuffer() = default;
  PinnedBuffer(const PinnedBuffer&) = delete;
  PinnedBuffer& operator=(const PinnedBuffer&) = delete;
  ~PinnedBuffer() { cudaFreeHost(data_); }
  void reserve(std::size_t n) {
    if (n <= capacity_) return;
    cudaFreeHost(data_);
    data_ = nullptr;
    capacity_ = 0;
    COLLIDE_CUDA_CHECK(cudaMallocHost(&data_, n * sizeof(T)));
    capacity_ = n;
  }
  T* data() const { return data_; }
  T& operator[](std::size_t k) const { return data_[k]; }

 private:
  T* data_ = nullptr;
  std::size_t capacity_ = 0;
};

/// Page-locked host memory that kernels write directly (mapped into the device's address space):
/// a kernel that knows how much to copy, where the host does not yet, copies it in one step.
template <class T>
class MappedBuffer {
 public:
  MappedBuffer() = default;
  explicit MappedBuffer(std::size_t n) { reserve(n); }
  MappedBuffer(const MappedBuffer&) = delete;
  MappedBuffer& operator=(const MappedBuffer&) = delete;
  ~MappedBuffer() { cudaFreeHost(host_); }
  /// Makes room for n elements (no kernel may be writing it); the contents are not kept when it grows.
  void reserve(std::size_t n) {
    if (n <= size_) return;
    cudaFreeHost(host_);
    host_ = device_ = nullptr;
    size_ = 0;
    COLLIDE_CUDA_CHECK(cudaHostAlloc(&host_, n * sizeof(T), cudaHostAllocMapped));
    COLLIDE_CUDA_CHECK(cudaHostGetDevicePointer(&device_, host_, 0));
    size_ = n;
  }
  /// For the host, once the kernels that wrote it have finished (the stream was synchronized).
  const T* host() const { return host_; }
  /// For kernels.
  T* device() const { return device_; }
  std::size_t size() const { return size_; }

 private:
  T* host_ = nullptr;
  T* device_ = nullptr;
  std::size_t size_ = 0;
};

/// An owned stream; each strategy queues its frame on its own.
class Stream {
 public:
  Stream() { COLLIDE_CUDA_CHECK(cudaStreamCreateWithFlags(&stream_, cudaStreamNonBlocking)); }
  Stream(const Stream&) = delete;
  Stream& operator=(const Stream&) = delete;
  ~Stream() { cudaStreamDestroy(stream_); }
  operator cudaStream_t() const { return stream_; }
  void synchronize() const { COLLIDE_CUDA_CHECK(cudaStreamSynchronize(stream_)); }

 private:
  cudaStream_t stream_ = nullptr;
};

/// An event that orders work between streams (no timing).
class Event {
 public:
  Event() { COLLIDE_CUDA_CHECK(cudaEventCreateWithFlags(&event_, cudaEventDisableTiming)); }
  Event(const Event&) = delete;
  Event& operator=(const Event&) = delete;
  ~Event() { cudaEventDestroy(event_); }
  void record(cudaStream_t stream) { COLLIDE_CUDA_CHECK(cudaEventRecord(event_, stream)); }
  /// Work queued on `stream` after this waits for the work recorded before it (none: no wait).
  void make_wait(cudaStream_t stream) const { COLLIDE_CUDA_CHECK(cudaStreamWaitEvent(stream, event_, 0)); }

 private:
  cudaEvent_t event_ = nullptr;
};

/// Strategy factories refuse to build without a device, naming the strategy and the reason.
inline void require_device(const char* strategy) {
  std::string why;
  if (!cuda_device_available(why))
    throw UnsupportedError(std::string("strategy '") + strategy + "' needs a GPU: " + why);
}

/// Threads the current device holds at once (every SM full): the size below which a launch leaves
/// it partly idle.
inline std::size_t resident_threads() {
  int device = 0, sms = 0, per_sm = 0;
  COLLIDE_CUDA_CHECK(cudaGetDevice(&device));
  COLLIDE_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device));
  COLLIDE_CUDA_CHECK(cudaDeviceGetAttribute(&per_sm, cudaDevAttrMaxThreadsPerMultiProcessor, device));
  return std::size_t(sms) * std::size_t(per_sm);
}

/// Threads of `kernel`, in blocks of `block` with `shared` bytes of dynamic shared memory each,
/// that the current device holds at once (its occupancy): a grid-stride loop over as many keeps
/// every thread busy without waiting for a free SM.
template <class Kernel>
std::size_t resident_threads_of(Kernel kernel, int block, std::size_t shared = 0) {
  int device = 0, sms = 0, blocks = 0;
  COLLIDE_CUDA_CHECK(cudaGetDevice(&device));
  COLLIDE_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device));
  COLLIDE_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&blocks, kernel, block, shared));
  return std::size_t(std::max(blocks, 1)) * std::size_t(sms) * std::size_t(block);
}

/// Kernel launches are checked right after they are queued.
#define COLLIDE_CUDA_CHECK_LAUNCH() COLLIDE_CUDA_CHECK(cudaGetLastError())

}  // namespace collide::gpu
