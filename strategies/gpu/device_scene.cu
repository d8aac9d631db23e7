#include <vector>

#include "device_scene.cuh"

namespace collide::gpu {
namespace {

// With an extent target, each block folds its boxes into the frame's extent as it writes them.
__global__ void cube_boxes(const DevicePose* poses, const uint32_t* object_mesh, const MeshSphere* spheres, uint32_t n,
                           Aabb* boxes, ExtentTarget extent) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  ExtentShare share;
  if (i < n) {
    const Aabb box = cube_box(poses[i].affine, poses[i].stretch, spheres[object_mesh[i]]);
    boxes[i] = box;
    if (extent.extent) share.add(box);
  }
  if (extent.extent) fold_extent(share, extent, n);
}

__global__ void tight_boxes(const DevicePose* poses, const uint32_t* object_mesh, const Triangle<double>* triangles,
                            const uint32_t* mesh_first, const uint32_t* mesh_count, uint32_t n, Aabb* boxes,
                            ExtentTarget extent) {
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  ExtentShare share;
  if (i < n) {
    const uint32_t m = object_mesh[i];
    const Aabb box = tight_box(poses[i].affine, triangles + mesh_first[m], mesh_count[m]);
    boxes[i] = box;
    if (extent.extent) share.add(box);
  }
  if (extent.extent) fold_extent(share, extent, n);
}

}  // namespace

DeviceScene::DeviceScene(const SceneGeometry& geometry, BoundsKind kind)
    : kind_(kind), objects_(uint32_t(geometry.object_count())), poses_(objects_) {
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
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
  boxes_.reserve(objects_);
}

void DevicePoses::stage(std::span<const Pose> poses) { stage_poses(poses.first(objects_), staged_.data()); }

void DevicePoses::upload(cudaStream_t stream, LaunchTally& tally) {
  if (objects_ == 0) return;
  poses_.upload(staged_.data(), objects_, stream);
  tally.add();
}

void DeviceScene::compute_boxes(cudaStream_t stream, int block_size, LaunchTally& tally, const DevicePose* poses,
                                ExtentTarget extent) {
  if (objects_ == 0) return;
  if (extent.extent) {
    COLLIDE_CUDA_CHECK(cudaMemsetAsync(extent.extent, 0, sizeof(ReducedExtent), stream));
    tally.add();
  }
  const uint32_t blocks = (objects_ + block_size - 1) / block_size;
  if (kind_ == BoundsKind::Cube) {
    cube_boxes<<<blocks, block_size, 0, stream>>>(poses, object_mesh_.data(), spheres_.data(), objects_,
                                                  boxes_.data(), extent);
  } else {
    tight_boxes<<<blocks, block_size, 0, stream>>>(poses, object_mesh_.data(), triangles_.data(),
                                                   mesh_first_.data(), mesh_count_.data(), objects_, boxes_.data(),
                                                   extent);
  }
  COLLIDE_CUDA_CHECK_LAUNCH();
  tally.add();
}

}  // namespace collide::gpu
