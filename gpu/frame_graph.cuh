#pragma once
// Launch accounting, CUDA graphs and dependent launches. At the earlier CUDA port's sizes a frame is a dozen
// tiny kernels, so it costs what their launches cost; a graph replays the same fixed sequence with
// one submission, and a dependent launch places a kernel's blocks before the one before it ends.
#include <chrono>
#include <cstddef>
#include <utility>

#include "collide/timing.hpp"
#include "gpu/cuda_check.hpp"

namespace collide::gpu {

/// Device operations queued this frame (kernels, copies, memsets) and the host calls that queued
/// them. Every launch site tallies itself; CUB's sort is counted once by capturing it (below).
/// The frame's synchronizations go through `wait`, which counts them and the time the host spent
/// blocked in them: at the earlier CUDA port's sizes a frame's cost is its round trips, not its kernels.
struct LaunchTally {
  std::size_t operations = 0, submissions = 0, waits = 0;
  double wait_seconds = 0;
  void add(std::size_t n = 1) {
    operations += n;
    submissions += n;
  }
  void wait(cudaStream_t stream) {
    const auto start = std::chrono::steady_clock::now();
    COLLIDE_CUDA_CHECK(cudaStreamSynchronize(stream));
    wait_seconds += seconds_since(start);
    ++waits;
  }
};

/// Blocks of `block` threads for a thread an item: at least one, since a grid of none is a launch
/// error.
inline unsigned blocks_for(std::size_t items, unsigned block) {
  return unsigned(items ? (items + block - 1) / block : 1);
}

/// Launches `kernel` on `stream` with a thread for each of `items` (blocks_for), in blocks of
/// `block` threads and `shared` bytes of dynamic shared memory: checked and tallied like every
/// launch of a frame.
template <class... Params, class... Args>
void launch_items(std::size_t items, unsigned block, std::size_t shared, cudaStream_t stream, LaunchTally& tally,
                  void (*kernel)(Params...), Args&&... args) {
  kernel<<<blocks_for(items, block), block, shared, stream>>>(std::forward<Args>(args)...);
  COLLIDE_CUDA_CHECK(cudaGetLastError());
  tally.add();
}

/// Launches `kernel` like launch_items, as a programmatic dependent of the kernel queued before it
/// on `stream` (programmatic dependent launch, sm_90): its blocks may be placed on the SMs while
/// that kernel's last blocks still run, once every block of that kernel has called
/// let_next_kernel_start or finished, so that a kernel boundary costs the flush of the one before rather than
/// the drain of its last wave and the launch of the next one. The kernel must call
/// wait_for_previous_kernel from every thread before it reads what earlier kernels wrote or writes
/// what they read. In a graph the dependency is captured as a programmatic edge; after anything but
/// a kernel it is an ordinary one.
template <class... Params, class... Args>
void launch_dependent(std::size_t items, unsigned block, std::size_t shared, cudaStream_t stream, LaunchTally& tally,
                      void (*kernel)(Params...), Args&&... args) {
  cudaLaunchAttribute attribute{};
  attribute.id = cudaLaunchAttributeProgrammaticStreamSerialization;
  attribute.val.programmaticStreamSerializationAllowed = 1;
  cudaLaunchConfig_t config{};
  config.gridDim = dim3(blocks_for(items, block));
  config.blockDim = dim3(block);
  config.dynamicSmemBytes = shared;
  config.stream = stream;
  config.attrs = &attribute;
  config.numAttrs = 1;
  COLLIDE_CUDA_CHECK(cudaLaunchKernelEx(&config, kernel, std::forward<Args>(args)...));
  tally.add();
}

#ifdef __CUDACC__
/// In a kernel launched by launch_dependent: waits until the kernels before it on the stream have
/// finished and their writes are visible (otherwise it returns at once). Every thread calls it
/// before touching what they wrote or read; a thread that returned before it would let the kernel
/// finish ahead of the one it depends on.
__device__ __forceinline__ void wait_for_previous_kernel() { asm volatile("griddepcontrol.wait;" ::: "memory"); }

/// Lets the kernel queued after this one by launch_dependent place its blocks once every block of
/// this one has called it (or finished). It orders nothing: that kernel still waits for this one's
/// end (wait_for_previous_kernel) before it reads anything.
__device__ __forceinline__ void let_next_kernel_start() { asm volatile("griddepcontrol.launch_dependents;"); }
#endif

/// Captures what `queue` puts on `stream` into a new graph, without running it. The capture is
/// ended even when `queue` throws, so the stream stays usable.
template <class Queue>
cudaGraph_t capture(cudaStream_t stream, Queue&& queue) {
  COLLIDE_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
  cudaGraph_t graph = nullptr;
  try {
    queue();
  } catch (...) {
    cudaStreamEndCapture(stream, &graph);
    if (graph) cudaGraphDestroy(graph);
    throw;
  }
  COLLIDE_CUDA_CHECK(cudaStreamEndCapture(stream, &graph));
  return graph;
}

inline std::size_t graph_nodes(cudaGraph_t graph) {
  std::size_t nodes = 0;
  COLLIDE_CUDA_CHECK(cudaGraphGetNodes(graph, nullptr, &nodes));
  return nodes;
}

/// How many device operations `queue` puts on `stream` (captured, not run).
template <class Queue>
std::size_t count_operations(cudaStream_t stream, Queue&& queue) {
  cudaGraph_t graph = capture(stream, std::forward<Queue>(queue));
  const std::size_t nodes = graph_nodes(graph);
  cudaGraphDestroy(graph);
  return nodes;
}

/// A captured frame, replayed while what it was captured with (`version`) stays the same: the
/// buffers it reads and writes. A new version captures again.
class FrameGraph {
 public:
  FrameGraph() = default;
  FrameGraph(const FrameGraph&) = delete;
  FrameGraph& operator=(const FrameGraph&) = delete;
  ~FrameGraph() { reset(); }

  /// Queues the frame on `stream` as one graph launch; returns its device operations.
  template <class Queue>
  std::size_t launch(cudaStream_t stream, std::size_t version, Queue&& queue) {
    if (!exec_ || version != version_) {
      reset();
      cudaGraph_t graph = capture(stream, std::forward<Queue>(queue));
      nodes_ = graph_nodes(graph);
      const cudaError_t status = cudaGraphInstantiate(&exec_, graph, 0);
      cudaGraphDestroy(graph);
      COLLIDE_CUDA_CHECK(status);
      version_ = version;
    }
    COLLIDE_CUDA_CHECK(cudaGraphLaunch(exec_, stream));
    return nodes_;
  }

  void reset() {
    if (exec_) cudaGraphExecDestroy(exec_);
    exec_ = nullptr;
  }

 private:
  cudaGraphExec_t exec_ = nullptr;
  std::size_t version_ = 0, nodes_ = 0;
};

/// Times a stretch of a stream with a pair of events; a stretch skipped this frame (nothing queued
/// in it, nothing recorded) reads zero.
class EventPair {
 public:
  EventPair() {
    COLLIDE_CUDA_CHECK(cudaEventCreate(&begin_));
    COLLIDE_CUDA_CHECK(cudaEventCreate(&end_));
  }
  EventPair(const EventPair&) = delete;
  EventPair& operator=(const EventPair&) = delete;
  ~EventPair() {
    cudaEventDestroy(begin_);
    cudaEventDestroy(end_);
  }
  void begin(cudaStream_t stream) {
    COLLIDE_CUDA_CHECK(cudaEventRecord(begin_, stream));
    recorded_ = true;
  }
  void end(cudaStream_t stream) { COLLIDE_CUDA_CHECK(cudaEventRecord(end_, stream)); }
  /// Until the next begin, seconds() reads zero.
  void skip() { recorded_ = false; }
  cudaEvent_t begin_event() const { return begin_; }
  cudaEvent_t end_event() const { return end_; }
  /// Seconds between the two; both must have completed (the stream was synchronized).
  double seconds() const {
    if (!recorded_) return 0;
    float ms = 0;
    COLLIDE_CUDA_CHECK(cudaEventElapsedTime(&ms, begin_, end_));
    return 1e-3 * double(ms);
  }

 private:
  cudaEvent_t begin_ = nullptr, end_ = nullptr;
  bool recorded_ = false;
};

}  // namespace collide::gpu
