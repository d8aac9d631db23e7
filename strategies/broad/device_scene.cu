#include <algorithm>
#include <chrono>
#include <vector>

#include "device_scene.cuh"
#include "strategies/registry.hpp"

namespace collide::gpu {
namespace {

// Shared memory a thread of cube_boxes: a pose, and a box.
constexpr std::size_t kCubeStagedBytes = sizeof(DevicePose) + sizeof(Aabb);

// With an extent target, each block folds its boxes into the frame's extent as it writes them.
// The block's poses come into shared memory by asynchronous copies (start_load_to_shared) and its
// boxes leave through it a word a thread: read and written a struct a thread (112-byte poses,
// 48-byte boxes), each warp's access would touch a sector a lane. Each block takes a tile of
// blockDim objects after another, the next tile's poses coming in while it stages and writes the
// boxes of the one before, and folds its extent once, at the end (docs/decisions/box-kernel.md
// says what else was tried). Both box kernels are bounded to 64 registers, so that every block
// size a policy may ask for launches. Both zero `zeroed_count`
// (where not null: the frame's pair count) from their first thread, in place of a memset node,
// and both key the boxes where the target asks (write_key), from the block's copy of the plan.
__global__ void __launch_bounds__(kMaxBlockSize)
    cube_boxes(const DevicePose* poses, const uint32_t* object_mesh, const MeshSphere* spheres, uint32_t n, Aabb* boxes,
               ExtentTarget extent, unsigned long long* zeroed_count) {
  let_next_kernel_start();  // a kernel launched as its dependent may take the SMs its blocks leave
  if (zeroed_count && blockIdx.x == 0 && threadIdx.x == 0) *zeroed_count = 0;
  extern __shared__ __align__(16) unsigned long long staged[];  // kCubeStagedBytes a thread
  __shared__ CellPlan key_plan;
  __shared__ unsigned size_bins[cells::kSizeBins];
  const SizeCount sizes{size_bins};
  if (extent.counts_sizes()) sizes.zero();  // before the first wait's barrier
  auto* staged_poses = reinterpret_cast<DevicePose*>(staged);
  auto* staged_boxes = reinterpret_cast<Aabb*>(staged_poses + blockDim.x);
  const uint32_t t = threadIdx.x, stride = gridDim.x * blockDim.x;  // every block starts below n
  if (extent.key_plan && t == 0) key_plan = *extent.key_plan;       // read after the first wait's barrier
  ExtentShare share;
  uint32_t first = blockIdx.x * blockDim.x;
  start_load_to_shared(poses + first, staged_poses, min(blockDim.x, n - first));
  for (; first < n; first += stride) {
    const uint32_t here = min(blockDim.x, n - first);
    // This tile's poses in; and the tile before's boxes copied out (its copy came before this barrier).
    finish_load_to_shared();
    Aabb box{};
    if (t < here) {
      box = cube_box(staged_poses[t].affine, staged_poses[t].stretch, spheres[object_mesh[first + t]]);
      if (extent.extent) share.add(box, extent.counts_sizes() && !(extent.key_plan && left_out(key_plan, box)));
      if (extent.counts_sizes()) sizes.add(box);
    }
    __syncthreads();  // every pose read: the next tile's may come in
    if (first + stride < n)
      start_load_to_shared(poses + first + stride, staged_poses, min(blockDim.x, n - first - stride));
    if (t < here) {
      staged_boxes[t] = box;
      if (extent.key_plan) write_key(extent, key_plan, first + t, box);
    }
    __syncthreads();
    copy_words(staged_boxes, boxes + first, here);
  }
  if (extent.extent) fold_extent(share, extent, n, sizes);
}

__global__ void __launch_bounds__(kMaxBlockSize)
    tight_boxes(const DevicePose* poses, const uint32_t* object_mesh, const Triangle<double>* triangles,
                const uint32_t* mesh_first, const uint32_t* mesh_count, uint32_t n, Aabb* boxes, ExtentTarget extent,
                unsigned long long* zeroed_count) {
  let_next_kernel_start();
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (zeroed_count && i == 0) *zeroed_count = 0;
  __shared__ CellPlan key_plan;
  __shared__ unsigned size_bins[cells::kSizeBins];
  const SizeCount sizes{size_bins};
  if (extent.key_plan || extent.counts_sizes()) {
    if (threadIdx.x == 0 && extent.key_plan) key_plan = *extent.key_plan;
    if (extent.counts_sizes()) sizes.zero();
    __syncthreads();
  }
  ExtentShare share;
  if (i < n) {
    const uint32_t m = object_mesh[i];
    const Aabb box = tight_box(poses[i].affine, triangles + mesh_first[m], mesh_count[m]);
    boxes[i] = box;
    if (extent.extent) share.add(box, extent.counts_sizes() && !(extent.key_plan && left_out(key_plan, box)));
    if (extent.counts_sizes()) sizes.add(box);
    if (extent.key_plan) write_key(extent, key_plan, i, box);
  }
  if (extent.extent) fold_extent(share, extent, n, sizes);
}

}  // namespace

DeviceScene::DeviceScene(const SceneGeometry& geometry, BoundsKind kind, bool registered_path, PoseUpload upload)
    : kind_(kind), objects_(uint32_t(geometry.object_count())), poses_(objects_, registered_path, upload) {
  std::vector<MeshSphere> spheres;
  std::vector<Triangle<double>> triangles;
  std::vector<uint32_t> first, count;
  for (const Mesh& mesh : geometry.meshes) {
    spheres.push_back(bounding_sphere(mesh));
    first.push_back(uint32_t(triangles.size()));
    count.push_back(uint32_t(mesh.size()));
    if (kind == BoundsKind::Tight) triangles.insert(triangles.end(), mesh.begin(), mesh.end());
  }
  // Uploaded once, synchronously: set-up is not part of any frame.
  object_mesh_.upload(geometry.object_mesh.data(), objects_, nullptr);
  spheres_.upload(spheres.data(), spheres.size(), nullptr);
  mesh_first_.upload(first.data(), first.size(), nullptr);
  mesh_count_.upload(count.data(), count.size(), nullptr);
  if (kind == BoundsKind::Tight) triangles_.upload(triangles.data(), triangles.size(), nullptr);
  // Room for the largest block a policy may ask for (1024 threads: 160 KB, above the 48 KB a
  // launch gets without asking).
  COLLIDE_CUDA_CHECK(cudaFuncSetAttribute(cube_boxes, cudaFuncAttributeMaxDynamicSharedMemorySize,
                                          int(kMaxBlockSize * kCubeStagedBytes)));
  // A block of 256 takes 44 KB (40 of staging, 4 of the extent's fold): the most shared memory an
  // SM has, so that registers, not the carve-out, bound the blocks resident.
  COLLIDE_CUDA_CHECK(cudaFuncSetAttribute(cube_boxes, cudaFuncAttributePreferredSharedMemoryCarveout,
                                          int(cudaSharedmemCarveoutMaxShared)));
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
  boxes_.reserve(objects_);
}

namespace {

// The poses as the device reads them, from the poses as the host holds them (stage_poses' rule).
__global__ void rewrite_poses(const Pose* raw, uint32_t n, DevicePose* poses) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const Pose& p = raw[i];
  poses[i] = {p.affine, p.stretch, p.similarity ? p.scale : 0.0};
}

// The device's poses of the first n, rigid, as the host's device_pose_of would write them.
template <class T>
__global__ void rebuild_rigid_poses(const RigidPose<T>* rigid, uint32_t n, DevicePose* poses) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  poses[i] = device_pose_of(rigid[i]);
}

// Stages `slice` (poses first.. of the frame) rigid into `staged` and queues its upload to `device`
// on `stream`; false, nothing queued, where a pose of it has no rigid form.
template <class T>
bool stage_and_upload_rigid(std::span<const Pose> slice, std::size_t first, PinnedBuffer<RigidPose<T>>& staged,
                            DeviceBuffer<RigidPose<T>>& device, uint32_t objects, cudaStream_t stream) {
  staged.reserve(objects);
  device.reserve(objects);
  if (!stage_rigid_poses(slice, staged.data() + first)) return false;
  COLLIDE_CUDA_CHECK(cudaMemcpyAsync(device.data() + first, staged.data() + first, slice.size() * sizeof(RigidPose<T>),
                                     cudaMemcpyHostToDevice, stream));
  return true;
}

// Whether `poses` lie in page-locked memory registered with the device (or allocated by it).
bool registered(std::span<const Pose> poses) {
  if (poses.empty()) return false;
  cudaPointerAttributes attributes{};
  if (cudaPointerGetAttributes(&attributes, poses.data()) != cudaSuccess) {
    (void)cudaGetLastError();  // an address the runtime does not know: plain host memory
    return false;
  }
  return attributes.type == cudaMemoryTypeHost;
}

}  // namespace

DevicePoses::DevicePoses(uint32_t objects, bool registered_path, PoseUpload upload)
    : objects_(objects), registered_path_(registered_path), upload_form_(upload) {
  poses_.reserve(objects);
}

bool DevicePoses::uploads_as_they_are(std::span<const Pose> poses) const {
  return registered_path_ && upload_form_ == PoseUpload::Affine && registered(poses);
}

DevicePoses::~DevicePoses() {
  // No error may leave a destructor: what the copies failed with is moot now.
  cudaStreamSynchronize(ahead_stream_);
}

std::size_t DevicePoses::stage_in_slices(std::span<const Pose> poses, cudaStream_t stream) {
  // Slices of 64K poses (7 MB): a million poses go in 16, and a frame of the earlier port's sizes
  // in one, as before.
  constexpr std::size_t kSlice = kPoseSlice;
  staged_.reserve(objects_);
  // A slice in its rigid form where every pose of it, and of the slices before it, has one.
  const auto staged_rigid = [&](std::size_t first, std::size_t count) -> bool {
    const std::span<const Pose> slice = poses.subspan(first, count);
    return upload_form_ == PoseUpload::Rigid
               ? stage_and_upload_rigid(slice, first, staged_rigid_, rigid_, objects_, stream)
               : stage_and_upload_rigid(slice, first, staged_rigid_float_, rigid_float_, objects_, stream);
  };
  bool rigid = upload_form_ != PoseUpload::Affine;
  rigid_objects_ = 0;
  std::size_t operations = 0;
  for (std::size_t first = 0; first < poses.size(); first += kSlice) {
    const std::size_t count = std::min(kSlice, poses.size() - first);
    rigid = rigid && staged_rigid(first, count);
    if (rigid) {
      rigid_objects_ = first + count;
    } else {
      stage_poses(poses.subspan(first, count), staged_.data() + first);
      COLLIDE_CUDA_CHECK(cudaMemcpyAsync(poses_.data() + first, staged_.data() + first, count * sizeof(DevicePose),
                                         cudaMemcpyHostToDevice, stream));
    }
    ++operations;
  }
  return operations;
}

void DevicePoses::rebuild_rigid(cudaStream_t stream, LaunchTally& tally) {
  if (rigid_objects_ == 0) return;
  rebuild_from(upload_form_ == PoseUpload::Rigid ? static_cast<const void*>(rigid_.data()) : rigid_float_.data(),
               uint32_t(rigid_objects_), stream, tally);
}

void DevicePoses::rebuild_from(const void* rigid, uint32_t n, cudaStream_t stream, LaunchTally& tally) {
  if (n == 0) return;
  if (upload_form_ == PoseUpload::Rigid)
    rebuild_rigid_poses<<<blocks_for(n, 256), 256, 0, stream>>>(static_cast<const RigidPose<double>*>(rigid), n,
                                                                poses_.data());
  else
    rebuild_rigid_poses<<<blocks_for(n, 256), 256, 0, stream>>>(static_cast<const RigidPose<float>*>(rigid), n,
                                                                poses_.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add();
}

void* DevicePoses::rigid_buffer(bool ahead) {
  const std::size_t n = std::max<uint32_t>(objects_, 1);
  if (upload_form_ == PoseUpload::Rigid) {
    DeviceBuffer<RigidPose<double>>& b = ahead ? ahead_rigid_ : rigid_;
    b.reserve(n);
    return b.data();
  }
  DeviceBuffer<RigidPose<float>>& b = ahead ? ahead_rigid_float_ : rigid_float_;
  b.reserve(n);
  return b.data();
}

void DevicePoses::rewrite(const Pose* raw, cudaStream_t stream, LaunchTally& tally) {
  rewrite_poses<<<blocks_for(objects_, 256), 256, 0, stream>>>(raw, objects_, poses_.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add();
}

void DevicePoses::stage_and_upload(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally,
                                   const void* rigid) {
  poses = poses.first(objects_);
  last_upload_ = &upload_;
  if (rigid && upload_form_ != PoseUpload::Affine) {
    void* device = rigid_buffer(false);
    upload_.begin(stream);
    COLLIDE_CUDA_CHECK(cudaMemcpyAsync(device, rigid, objects_ * rigid_bytes(), cudaMemcpyHostToDevice, stream));
    upload_.end(stream);
    tally.add();
    rigid_objects_ = objects_;
    rebuild_rigid(stream, tally);
    stage_seconds_ = 0;
    return;
  }
  if (uploads_as_they_are(poses)) {
    raw_.reserve(objects_);
    upload_.begin(stream);
    raw_.upload(poses.data(), objects_, stream);
    upload_.end(stream);
    tally.add();
    rewrite(raw_.data(), stream, tally);
    stage_seconds_ = 0;
    return;
  }
  const auto start = std::chrono::steady_clock::now();
  upload_.begin(stream);
  tally.add(stage_in_slices(poses, stream));
  upload_.end(stream);
  stage_seconds_ = seconds_since(start);
  rebuild_rigid(stream, tally);  // after the upload's timing: device work, not the bus
}

void DevicePoses::prefetch(std::span<const Pose> next, const void* next_rigid) {
  ahead_poses_ = {};
  if (objects_ == 0 || next.size() < objects_) return;
  const bool rigid = next_rigid && upload_form_ != PoseUpload::Affine;
  if (!rigid && !uploads_as_they_are(next.first(objects_))) return;
  void* device = rigid ? rigid_buffer(true) : nullptr;
  if (!rigid) ahead_raw_.reserve(objects_);
  // Behind the rewriting of the last upload ahead, which reads the buffer this one overwrites.
  ahead_rewritten_.make_wait(ahead_stream_);
  ahead_slot_ ^= 1;
  ahead_upload_[ahead_slot_].begin(ahead_stream_);
  if (rigid)
    COLLIDE_CUDA_CHECK(
        cudaMemcpyAsync(device, next_rigid, objects_ * rigid_bytes(), cudaMemcpyHostToDevice, ahead_stream_));
  else ahead_raw_.upload(next.data(), objects_, ahead_stream_);
  ahead_upload_[ahead_slot_].end(ahead_stream_);
  ahead_uploaded_.record(ahead_stream_);
  ahead_poses_ = next.first(objects_);
  ahead_is_rigid_ = rigid;
}

bool DevicePoses::take_prefetched(std::span<const Pose> poses, cudaStream_t stream, LaunchTally& tally) {
  const bool same = !ahead_poses_.empty() && poses.data() == ahead_poses_.data() && poses.size() >= objects_;
  ahead_poses_ = {};
  if (!same) return false;
  ahead_uploaded_.make_wait(stream);
  if (ahead_is_rigid_) rebuild_from(rigid_buffer(true), objects_, stream, tally);
  else rewrite(ahead_raw_.data(), stream, tally);
  ahead_rewritten_.record(stream);
  last_upload_ = &ahead_upload_[ahead_slot_];
  stage_seconds_ = 0;
  return true;
}

void DeviceScene::compute_boxes(cudaStream_t stream, int block_size, LaunchTally& tally, const DevicePose* poses,
                                ExtentTarget extent, unsigned long long* zeroed_count) {
  if (objects_ == 0) {
    if (zeroed_count) {  // no kernel to zero it
      COLLIDE_CUDA_CHECK(cudaMemsetAsync(zeroed_count, 0, sizeof *zeroed_count, stream));
      tally.add();
    }
    return;
  }
  if (extent.extent && !extent.plan) {  // with a plan, the last block left it zeroed
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(extent.extent, 0, sizeof(ReducedExtent), stream));
    tally.add();
  }
  const uint32_t blocks = blocks_for(objects_, unsigned(block_size));
  if (kind_ == BoundsKind::Cube) {
    // As many blocks as the card holds at once, each looping over tiles (its fold of the extent
    // then comes once a block, not once a tile).
    if (cube_block_size_ != block_size) {
      cube_resident_blocks_ =
          uint32_t(resident_threads_of(cube_boxes, block_size, block_size * kCubeStagedBytes) / block_size);
      cube_block_size_ = block_size;
    }
    cube_boxes<<<std::min(blocks, cube_resident_blocks_), block_size, block_size * kCubeStagedBytes, stream>>>(
        poses, object_mesh_.data(), spheres_.data(), objects_, boxes_.data(), extent, zeroed_count);
  } else {
    tight_boxes<<<blocks, block_size, 0, stream>>>(poses, object_mesh_.data(), triangles_.data(), mesh_first_.data(),
                                                   mesh_count_.data(), objects_, boxes_.data(), extent, zeroed_count);
  }
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add();
}

}  // namespace collide::gpu
