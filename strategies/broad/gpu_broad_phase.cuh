#pragma once
// The GPU side of the broad phase. Each frame: poses up, boxes on the device (DeviceScene), an
// optional ordering step (a sort), then kernels that push every overlapping pair into a sink; the
// pairs come back once per frame through pinned memory.
#include <chrono>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "collide/error.hpp"
#include "collide/timing.hpp"
#include "gpu/frame_graph.cuh"
#include "gpu/pair_output.cuh"
#include "strategies/broad/device_scene.cuh"
#include "strategies/broad/frame_extent.cuh"
#include "strategies/broad_phase.hpp"
#include "strategies/registry.hpp"

namespace collide::gpu {

class GpuBroadPhase : public BroadPhase {
 public:
  /// `sweep_axis`: the axis a sweeping strategy sweeps (-1: the frame's largest spread).
  GpuBroadPhase(const StrategyOptions& options, int sweep_axis)
      : options_(options), sweep_axis_(sweep_axis), output_(options.pair_capacity) {
    require_block_size(options);
  }
  void prepare(const SceneGeometry& geometry) final {
    stream_ = own_stream_;
    scene_.emplace(geometry, options_.bounds, options_.uploads_ahead(), options_.pose_upload);
    graph_.reset();
    frames_ = 0;
    restart(scene_->objects());
  }
  Candidates find(const FramePoses& poses, Handoff handoff) final {
    host_poses_ = poses.host;
    if (poses.resident) {
      if (handoff != Handoff::Queued)
        throw UnsupportedError("poses resident on the device hand their candidates over queued (a chained frame)");
      queue_frame(*poses.resident);
      return pending_candidates();
    }
    if (handoff == Handoff::Queued) {
      queue_frame(poses);
      return pending_candidates();
    }
    const std::size_t count = run_frame(poses);
    if (handoff == Handoff::Host) output_.download(count, stream_, tally_, download_, host_pairs_);
    finish_profile();
    if (handoff == Handoff::Host) {
      Candidates c;
      c.host_pairs = host_pairs_;
      c.host_poses = host_poses_;
      c.device_poses = frame_poses_;
      return c;
    }
    return device_candidates(count);
  }
  Candidates settle(bool& emitted_again) final {
    const std::size_t overflows = output_.overflows();
    const std::size_t count = settle(/*completed=*/true);
    emitted_again = output_.overflows() != overflows;
    finish_profile();
    return device_candidates(count);
  }
  /// Reads the frame's timing events here, not as the frame ends: a caller that does not ask
  /// (a frame timed without its profile) does not wait on the queries.
  std::optional<DeviceProfile> last_profile() const final {
    DeviceProfile p = profile_;
    p.transfer_seconds = scene_->poses().upload_seconds() + download_.seconds();
    p.device_seconds = compute_.seconds();
    p.started = compute_.begin_event();
    return p;
  }

 protected:
  virtual void restart(uint32_t objects) = 0;
  /// Where the box kernel reduces the frame's extent, for strategies that need it (none: no
  /// reduction).
  virtual ExtentTarget extent_target() { return {}; }
  /// Work done once a frame before emitting (sorting); not repeated when the pair buffer overflows.
  virtual void order(const Aabb* boxes, uint32_t n) = 0;
  /// Pushes every overlapping pair, canonical and once; may run twice a frame after an overflow.
  virtual void emit(const Aabb* boxes, uint32_t n, PairSink sink) = 0;
  /// Whether a frame's device work is the same fixed sequence every frame, so a graph can replay it
  /// (not where the host decides mid-frame how many passes to run).
  virtual bool frame_capturable() const { return true; }
  /// Passes of an iterative sort in the last frame (odd-even transposition).
  virtual std::size_t sort_passes() const { return 0; }
  /// Launches `kernel` with a thread for each of `items`, in blocks of the policy's size, on the
  /// strategy's stream: checked and tallied like every launch of a frame.
  template <class... Params, class... Args>
  void launch_per_item(uint32_t items, void (*kernel)(Params...), Args&&... args) {
    launch_items(items, unsigned(options_.block_size), 0, stream_, tally_, kernel, std::forward<Args>(args)...);
  }
  /// launch_per_item as a programmatic dependent of the kernel before it (gpu::launch_dependent).
  template <class... Params, class... Args>
  void launch_dependent_per_item(uint32_t items, void (*kernel)(Params...), Args&&... args) {
    launch_dependent(items, unsigned(options_.block_size), 0, stream_, tally_, kernel, std::forward<Args>(args)...);
  }

  StrategyOptions options_;
  int sweep_axis_;
  Stream own_stream_;
  /// Where the frame's work goes: the phase's own stream, or, for poses written on the device,
  /// the stream that wrote them (queue_frame).
  cudaStream_t stream_ = own_stream_;

 private:
  /// Queues the frame's device work and waits for its pair count (the pairs stay on the device).
  std::size_t run_frame(const FramePoses& poses) {
    queue_frame(poses);
    return settle(/*completed=*/false);
  }
  /// The pair count once the frame's work is queued (`completed`: and done, waited for by another
  /// stream), having emitted again into a larger buffer while the pairs did not fit.
  std::size_t settle(bool completed) {
    return output_.settle([&](PairSink sink) { emit(scene_->boxes(), scene_->objects(), sink); }, stream_, tally_,
                          completed);
  }
  Candidates device_candidates(std::size_t count) const {
    Candidates c;
    c.where = Handoff::Device;
    c.device_pairs = output_.pairs();
    c.count = count;
    c.host_poses = host_poses_;
    c.device_poses = frame_poses_;
    return c;
  }
  Candidates pending_candidates() const {
    Candidates c = device_candidates(output_.capacity());
    c.where = Handoff::Queued;
    c.pending_count = output_.device_count();
    c.stream = stream_;
    return c;
  }
  /// Queues the frame's device work from host poses: uploaded ahead (the last frame's `next`), or
  /// uploaded now (in the rigid form as the caller holds it, where it holds this phase's); then, with
  /// --upload-ahead, the next frame's upload where the caller knows it.
  void queue_frame(const FramePoses& poses) {
    stream_ = own_stream_;
    tally_ = {};
    DevicePoses& device_poses = scene_->poses();
    const bool held_rigid = poses.rigid_form == options_.pose_upload && poses.rigid_form != PoseUpload::Affine;
    if (!device_poses.take_prefetched(poses.host, stream_, tally_))
      device_poses.stage_and_upload(poses.host, stream_, tally_, held_rigid ? poses.rigid : nullptr);
    stage_seconds_ = device_poses.stage_seconds();
    queue_device_frame(device_poses.data());
    if (options_.uploads_ahead() && !poses.next.empty())
      device_poses.prefetch(poses.next, held_rigid ? poses.next_rigid : nullptr);
  }
  /// Queues the frame's device work from poses written on the device, after their writing: on
  /// the stream that wrote them (the phases of a frame run one after another anyway, and one
  /// stream orders them without a wait across streams).
  void queue_frame(const ResidentPoses& poses) {
    tally_ = {};
    stage_seconds_ = 0;
    stream_ = poses.stream;
    scene_->poses().skip_upload();  // nothing crosses the bus: the transfer is zero
    queue_device_frame(poses.poses);
  }
  /// Queues the frame's device work on `poses`, up to the copy of its pair count to the host.
  void queue_device_frame(const DevicePose* poses) {
    // A graph captured on other poses (a run that switched between host and device motion) reads
    // the wrong buffer: it is captured again.
    if (poses != frame_poses_) graph_.reset();
    frame_poses_ = poses;
    download_.skip();  // recorded again where the frame's pairs come to the host (Handoff::Host)
    compute_.begin(stream_);
    const auto device_frame = [&] {
      // The boxes' kernel zeroes the pair count: one node fewer than a memset of its own.
      scene_->compute_boxes(stream_, options_.block_size, tally_, frame_poses_, extent_target(), output_.sink().count);
      order(scene_->boxes(), scene_->objects());
      emit(scene_->boxes(), scene_->objects(), output_.sink());
      output_.request_count(stream_, tally_);
    };
    // The first frame runs directly: it sizes every buffer that the captured frames then reuse.
    if (options_.graphs && frame_capturable() && frames_ > 0) {
      const LaunchTally before = tally_;  // what capturing tallies is replaced by the graph's nodes
      const std::size_t nodes = graph_.launch(stream_, output_.version(), device_frame);
      tally_ = before;
      tally_.operations += nodes;
      tally_.submissions += 1;
    } else {
      device_frame();
    }
    compute_.end(stream_);  // a re-emit after an overflow is not in it: the overflow is the policy's cost
  }
  /// The frame's counts; its event times wait for last_profile().
  void finish_profile() {
    profile_ = {
        0, 0, tally_.operations, tally_.submissions, sort_passes(), stage_seconds_, tally_.waits, tally_.wait_seconds};
    ++frames_;
  }

 protected:
  std::optional<DeviceScene> scene_;
  PairOutput output_;
  LaunchTally tally_;  ///< every launch site of the frame adds to it
  FrameGraph graph_;
  EventPair compute_, download_;
  DeviceProfile profile_;
  const DevicePose* frame_poses_ = nullptr;  ///< the poses of the frame queued last
  std::span<const Pose> host_poses_;         ///< the same on the host, where they came from there
  std::vector<Pair> host_pairs_;             ///< a frame handed over on the host
  double stage_seconds_ = 0;
  std::size_t frames_ = 0;
};

/// Strategies that sort (key, object) pairs by 32-bit keys with CUB's radix sort.
class KeySortPhase : public GpuBroadPhase {
 public:
  using GpuBroadPhase::GpuBroadPhase;

 protected:
  /// Sizes the key buffers, the extent and the sort's scratch for n objects whose keys lie below
  /// 2^key_bits (the sort's passes cover only those), so that no frame allocates (a captured
  /// frame must not).
  void reserve_keys(uint32_t n, int key_bits = 32);
  /// Sorts keys_ and ids_ (n of them) by key.
  void radix_sort(uint32_t n);

  DeviceBuffer<uint32_t> keys_, ids_, keys_alt_, ids_alt_;
  DeviceBuffer<ReducedExtent> extent_;  ///< this frame's, where a strategy needs it (the sweep axis, a grid)
  DeviceBuffer<unsigned char> sort_temp_;
  std::size_t sort_temp_bytes_ = 0;
  std::optional<std::size_t> radix_operations_;  ///< what one CUB sort queues, counted once by capture
  int key_bits_ = 32;
};

/// Sorting strategies share the rest: the sweep axis, the keys, and the sweep over sorted keys.
/// Keys are the boxes' minima on the axis rounded down to float, as order-preserving integers;
/// rounding down keeps the sweep exact, since a key never exceeds the minimum it stands for.
class SortedSweep : public KeySortPhase {
 public:
  using KeySortPhase::KeySortPhase;

 protected:
  void restart(uint32_t objects) override;
  ExtentTarget extent_target() override { return {sweep_axis_ < 0 ? extent_.data() : nullptr}; }
  void order(const Aabb* boxes, uint32_t n) final;
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) final;
  /// Leaves keys_ and ids_ sorted by key, for the boxes of this frame along the sweep axis.
  virtual void sort(const Aabb* boxes, uint32_t n) = 0;

  /// keys_[i], ids_[i] = key of box i, i (in object order).
  void keys_in_object_order(const Aabb* boxes, uint32_t n);
  /// keys_[k] = key of box ids_[k] (in the order ids_ holds from the previous frame).
  void keys_in_previous_order(const Aabb* boxes, uint32_t n);
};

}  // namespace collide::gpu
