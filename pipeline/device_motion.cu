#include <algorithm>
#include <cub/device/device_radix_sort.cuh>
#include <string>

#include "collide/motion.hpp"
#include "device_motion.hpp"
#include "gpu/device_memory.cuh"
#include "gpu/device_pose.hpp"
#include "gpu/frame_graph.cuh"

namespace collide {

namespace {

constexpr unsigned kBlock = 256;

__device__ __forceinline__ gpu::DevicePose device_pose(const ObjectState& o) {
  // What make_similarity_pose makes of the state on the host (pose_of).
  return {state_affine(o), o.scale, o.scale};
}

__global__ void write_poses(const ObjectState* states, uint32_t n, gpu::DevicePose* poses) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) poses[i] = device_pose(states[i]);
}

/// A thread an object, in blocks of kBlock: the block's states come into shared memory and go back
/// with its poses through it, coalesced.
__global__ void __launch_bounds__(kBlock)
    advance_objects(MotionStep step, ObjectState* states, uint32_t n, uint64_t frame, gpu::DevicePose* poses) {
  static_assert(sizeof(gpu::DevicePose) <= sizeof(ObjectState));
  // One buffer, the states' and then the poses'.
  __shared__ __align__(16) unsigned long long staged[kBlock * sizeof(ObjectState) / sizeof(unsigned long long)];
  auto* staged_states = reinterpret_cast<ObjectState*>(staged);
  auto* staged_poses = reinterpret_cast<gpu::DevicePose*>(staged);
  const uint32_t first = blockIdx.x * kBlock, t = threadIdx.x;
  const uint32_t here = min(kBlock, n - first);
  gpu::load_to_shared(states + first, staged_states, here);
  gpu::DevicePose pose{};
  if (t < here) {
    ObjectState o = staged_states[t];
    advance_object(step, o, first + t, frame);
    staged_states[t] = o;
    pose = device_pose(o);
  }
  __syncthreads();
  gpu::copy_words(staged_states, states + first, here);
  __syncthreads();
  if (t < here) staged_poses[t] = pose;
  __syncthreads();
  gpu::copy_words(staged_poses, poses + first, here);
}

/// Impulse entries 2k and 2k + 1 of colliding pair k: keyed (object, partner), so that sorted by
/// key each object's entries are in ascending partner order, as the host sums them. `sides`
/// names the entry (2k: i gains delta; 2k + 1: j loses it).
__global__ void pair_impulses(const Pair* pairs, uint32_t count, const gpu::DevicePose* poses,
                              const uint32_t* object_mesh, const Vec3<double>* mesh_centers, const ObjectState* states,
                              Vec3<double>* deltas, unsigned char* exchanged, unsigned long long* keys,
                              uint32_t* sides) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= count) return;
  const Pair p = pairs[k];
  const Vec3<double> ci = poses[p.i].affine.apply(mesh_centers[object_mesh[p.i]]);
  const Vec3<double> cj = poses[p.j].affine.apply(mesh_centers[object_mesh[p.j]]);
  Vec3<double> delta{0, 0, 0};
  exchanged[k] = elastic_exchange(states[p.i], states[p.j], ci, cj, delta);
  deltas[k] = delta;
  keys[2 * k] = (unsigned long long)p.i << 32 | p.j;
  keys[2 * k + 1] = (unsigned long long)p.j << 32 | p.i;
  sides[2 * k] = 2 * k;
  sides[2 * k + 1] = 2 * k + 1;
}

/// The first entry of each object's run adds the run's impulses to its velocity one by one, in
/// the sorted order: the host's sums, rounded alike.
__global__ void apply_impulses(const unsigned long long* keys, const uint32_t* sides, uint32_t entries,
                               const Vec3<double>* deltas, const unsigned char* exchanged, ObjectState* states) {
  const uint32_t t = blockIdx.x * blockDim.x + threadIdx.x;
  if (t >= entries) return;
  const uint32_t object = uint32_t(keys[t] >> 32);
  if (t > 0 && uint32_t(keys[t - 1] >> 32) == object) return;
  if (!takes_impulses(states[object])) return;
  Vec3<double> v = states[object].velocity;
  for (uint32_t u = t; u < entries && uint32_t(keys[u] >> 32) == object; ++u) {
    const uint32_t pair = sides[u] / 2;
    if (!exchanged[pair]) continue;
    v = v + ((sides[u] & 1) ? -deltas[pair] : deltas[pair]);
  }
  states[object].velocity = v;
}

}  // namespace

struct DeviceMotion::State {
  MotionStep step;
  uint32_t objects = 0;
  gpu::Stream stream;
  gpu::DeviceBuffer<ObjectState> states;
  gpu::DeviceBuffer<gpu::DevicePose> poses;
  gpu::EventPair step_time;
  // The response's: the mesh centres the centroids come from, and per-frame scratch that grows.
  gpu::DeviceBuffer<uint32_t> object_mesh;
  gpu::DeviceBuffer<Vec3<double>> mesh_centers;
  gpu::PinnedBuffer<Pair> staged_pairs;
  gpu::DeviceBuffer<Pair> pairs;
  gpu::DeviceBuffer<Vec3<double>> deltas;
  gpu::DeviceBuffer<unsigned char> exchanged;
  gpu::DeviceBuffer<unsigned long long> keys, sorted_keys;
  gpu::DeviceBuffer<uint32_t> sides, sorted_sides;
  gpu::DeviceBuffer<unsigned char> sort_temp;
  bool responded = false;
  bool stepped = false;  ///< advanced at least once: the current poses are a step's
};

DeviceMotion::DeviceMotion(const SceneDescription& scene) {
  std::string why;
  if (!cuda_device_available(why)) throw UnsupportedError("--motion device needs a GPU: " + why);
  state_ = std::make_unique<State>();
  State& s = *state_;
  s.step = scene.motion_step();
  s.objects = uint32_t(scene.objects.size());
  s.states.upload(scene.objects.data(), s.objects, s.stream);
  s.poses.reserve(s.objects);
  if (scene.response == ResponseModel::Elastic) {
    std::vector<Vec3<double>> centers;
    for (const Mesh& mesh : scene.meshes) centers.push_back(bounding_sphere(mesh).center);
    const SceneGeometry geometry = scene.geometry();
    s.object_mesh.upload(geometry.object_mesh.data(), s.objects, s.stream);
    s.mesh_centers.upload(centers.data(), centers.size(), s.stream);
    s.stream.synchronize();  // the host vectors go out of scope
  }
  s.step_time.begin(s.stream);
  if (s.objects) {
    write_poses<<<gpu::blocks_for(s.objects, kBlock), kBlock, 0, s.stream>>>(s.states.data(), s.objects,
                                                                             s.poses.data());
    COLLIDE_CUDA_CHECK_LAUNCH();
  }
  s.step_time.end(s.stream);
}

DeviceMotion::~DeviceMotion() = default;

ResidentPoses DeviceMotion::poses() const { return {state_->poses.data(), state_->stream}; }

void DeviceMotion::respond(std::span<const Pair> colliding) {
  State& s = *state_;
  if (s.mesh_centers.capacity() == 0 && s.objects)
    throw UnsupportedError("DeviceMotion::respond: the scene has no response");
  s.step_time.begin(s.stream);
  s.responded = true;
  const auto count = uint32_t(colliding.size());
  if (count == 0) return;
  const std::size_t entries = 2 * std::size_t(count);
  // The stream's previous work has finished (the frame's detection waited for the poses it read
  // after it): the staging buffer is free.
  s.staged_pairs.reserve(count);
  std::copy(colliding.begin(), colliding.end(), s.staged_pairs.data());
  s.pairs.upload(s.staged_pairs.data(), count, s.stream);
  s.deltas.reserve(count);
  s.exchanged.reserve(count);
  s.keys.reserve(entries);
  s.sorted_keys.reserve(entries);
  s.sides.reserve(entries);
  s.sorted_sides.reserve(entries);
  pair_impulses<<<gpu::blocks_for(count, kBlock), kBlock, 0, s.stream>>>(
      s.pairs.data(), count, s.poses.data(), s.object_mesh.data(), s.mesh_centers.data(), s.states.data(),
      s.deltas.data(), s.exchanged.data(), s.keys.data(), s.sides.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
  std::size_t bytes = 0;
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, bytes, s.keys.data(), s.sorted_keys.data(),
                                                     s.sides.data(), s.sorted_sides.data(), int(entries), 0, 64,
                                                     s.stream));
  s.sort_temp.reserve(bytes);
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(s.sort_temp.data(), bytes, s.keys.data(), s.sorted_keys.data(),
                                                     s.sides.data(), s.sorted_sides.data(), int(entries), 0, 64,
                                                     s.stream));
  apply_impulses<<<gpu::blocks_for(entries, kBlock), kBlock, 0, s.stream>>>(s.sorted_keys.data(), s.sorted_sides.data(),
                                                                            uint32_t(entries), s.deltas.data(),
                                                                            s.exchanged.data(), s.states.data());
  COLLIDE_CUDA_CHECK_LAUNCH();
}

void DeviceMotion::advance(std::size_t frame) {
  State& s = *state_;
  if (!s.responded) s.step_time.begin(s.stream);
  s.responded = false;
  s.stepped = true;
  if (s.objects) {
    advance_objects<<<gpu::blocks_for(s.objects, kBlock), kBlock, 0, s.stream>>>(s.step, s.states.data(), s.objects,
                                                                                 frame, s.poses.data());
    COLLIDE_CUDA_CHECK_LAUNCH();
  }
  s.step_time.end(s.stream);
}

void DeviceMotion::download_poses(std::vector<Pose>& out) const {
  const State& s = *state_;
  std::vector<gpu::DevicePose> device(s.objects);
  if (s.objects)
    COLLIDE_CUDA_CHECK(cudaMemcpyAsync(device.data(), s.poses.data(), s.objects * sizeof(gpu::DevicePose),
                                       cudaMemcpyDeviceToHost, s.stream));
  s.stream.synchronize();
  out.resize(s.objects);
  for (uint32_t i = 0; i < s.objects; ++i) {
    out[i].affine = device[i].affine;
    out[i].similarity = true;
    out[i].scale = device[i].scale;
    out[i].stretch = device[i].stretch;
  }
}

std::vector<ObjectState> DeviceMotion::download_states() const {
  const State& s = *state_;
  std::vector<ObjectState> states(s.objects);
  if (s.objects)
    COLLIDE_CUDA_CHECK(cudaMemcpyAsync(states.data(), s.states.data(), s.objects * sizeof(ObjectState),
                                       cudaMemcpyDeviceToHost, s.stream));
  s.stream.synchronize();
  return states;
}

void DeviceMotion::wait() const { state_->stream.synchronize(); }

void DeviceMotion::time_frame(FrameStats& stats, bool step_in_span) const {
  const State& s = *state_;
  stats.motion_device_seconds = s.stepped ? s.step_time.seconds() : 0.0;
  stats.frame_device_seconds = 0;
  if (!s.stepped || !stats.narrow_profile || !stats.narrow_profile->finished) return;
  cudaEvent_t from = s.step_time.begin_event();
  if (!step_in_span) {
    if (!stats.broad_profile || !stats.broad_profile->started) return;
    from = stats.broad_profile->started;
  }
  float ms = 0;
  COLLIDE_CUDA_CHECK(cudaEventElapsedTime(&ms, from, stats.narrow_profile->finished));
  stats.frame_device_seconds = 1e-3 * double(ms);
}

}  // namespace collide
