// The geometry headers compiled for the device give the host's answers bit for bit: the same
// source, and one contraction policy (no FMA) on both sides. Also the host side of the CUDA
// helpers, which needs no GPU: the staging of poses and the message of a failed CUDA call.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "collide/error.hpp"
#include "collide/obb.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/tri_tri.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "gpu/cuda_check.hpp"
#include "gpu/device_pose.hpp"
#include "strategies/broad/device_scene.cuh"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

template <class T>
__global__ void triangle_kernel(const Triangle<T>* a, const Triangle<T>* b, int n, TriTest test, int* out) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) out[k] = triangles_intersect(test, a[k], b[k]);
}

template <class T>
__global__ void box_kernel(const Obb<T>* a, const Obb<T>* b, const Mat3<T>* r, const Vec3<T>* t, int n, int* out) {
  const int k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k < n) out[k] = obb_disjoint(a[k], b[k], r[k], t[k], T(1));
}

// Device buffers freed on scope exit, so that a failed assertion leaks nothing.
template <class T>
struct DeviceArray {
  T* data = nullptr;
  explicit DeviceArray(const std::vector<T>& host) {
    COLLIDE_CUDA_CHECK(cudaMalloc(&data, host.size() * sizeof(T)));
    COLLIDE_CUDA_CHECK(cudaMemcpy(data, host.data(), host.size() * sizeof(T), cudaMemcpyHostToDevice));
  }
  ~DeviceArray() { cudaFree(data); }
  std::vector<T> get(std::size_t n) const {
    std::vector<T> host(n);
    COLLIDE_CUDA_CHECK(cudaMemcpy(host.data(), data, n * sizeof(T), cudaMemcpyDeviceToHost));
    return host;
  }
};

#define SKIP_WITHOUT_DEVICE()                             \
  do {                                                    \
    std::string why;                                      \
    if (!cuda_device_available(why)) GTEST_SKIP() << why; \
  } while (0)

template <class T>
void check_triangles(uint64_t seed) {
  const int n = 1 << 16;
  std::vector<Triangle<T>> a(n), b(n);
  for (int k = 0; k < n; ++k)
    for (int v = 0; v < 3; ++v)
      for (int c = 0; c < 3; ++c) {
        a[k].v[v][c] = T(uniform(seed, k, 3 * v + c));
        // Every eighth pair shares a vertex: touching cases, where rounding matters most.
        b[k].v[v][c] = (k % 8 == 0 && v == 0) ? a[k].v[0][c] : T(uniform(seed, k, 9 + 3 * v + c));
      }
  DeviceArray<Triangle<T>> da(a), db(b);
  for (TriTest test : {TriTest::Sat, TriTest::Moller}) {
    DeviceArray<int> out(std::vector<int>(n, -1));
    triangle_kernel<<<(n + 255) / 256, 256>>>(da.data, db.data, n, test, out.data);
    COLLIDE_CUDA_CHECK(cudaGetLastError());
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
    const std::vector<int> got = out.get(n);
    int hits = 0;
    for (int k = 0; k < n; ++k) {
      ASSERT_EQ(got[k], int(triangles_intersect(test, a[k], b[k]))) << "pair " << k;
      hits += got[k];
    }
    EXPECT_GT(hits, n / 10);
    EXPECT_LT(hits, n * 9 / 10);
  }
}

TEST(DeviceGeometry, TriangleTestsGiveTheHostsAnswers) {
  SKIP_WITHOUT_DEVICE();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  check_triangles<double>(seed);
  check_triangles<float>(seed);
}

TEST(DeviceGeometry, BoxTestGivesTheHostsAnswers) {
  SKIP_WITHOUT_DEVICE();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  const int n = 1 << 16;
  std::vector<Obb<double>> a(n), b(n);
  std::vector<Mat3<double>> r(n);
  std::vector<Vec3<double>> t(n);
  for (int k = 0; k < n; ++k) {
    const double angle = 6.283185307179586 * uniform(seed, k, 0), c = std::cos(angle), s = std::sin(angle);
    r[k] = {{{c, 0, s}, {0, 1, 0}, {-s, 0, c}}};
    a[k] = {Mat3<double>::identity(), {0, 0, 0}, {uniform(seed, k, 1), uniform(seed, k, 2), uniform(seed, k, 3)}};
    b[k] = {Mat3<double>::identity(), {0, 0, 0}, {uniform(seed, k, 4), uniform(seed, k, 5), uniform(seed, k, 6)}};
    t[k] = {3 * uniform(seed, k, 7) - 1.5, 3 * uniform(seed, k, 8) - 1.5, 3 * uniform(seed, k, 9) - 1.5};
  }
  DeviceArray<Obb<double>> da(a), db(b);
  DeviceArray<Mat3<double>> dr(r);
  DeviceArray<Vec3<double>> dt(t);
  DeviceArray<int> out(std::vector<int>(n, -1));
  box_kernel<<<(n + 255) / 256, 256>>>(da.data, db.data, dr.data, dt.data, n, out.data);
  COLLIDE_CUDA_CHECK(cudaGetLastError());
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
  const std::vector<int> got = out.get(n);
  int disjoint = 0;
  for (int k = 0; k < n; ++k) {
    ASSERT_EQ(got[k], int(obb_disjoint(a[k], b[k], r[k], t[k], 1.0))) << "box pair " << k;
    disjoint += got[k];
  }
  EXPECT_GT(disjoint, n / 10);
  EXPECT_LT(disjoint, n * 9 / 10);
}

// The frame's extent as the box kernels fold it (each warp by shuffles, the warps by the block's
// first warp, then an atomic a value a block) against the host's fold of the same boxes, and the
// plan that the last block makes of it, which then leaves the extent zeroed for the next frame;
// and the pair count the kernels zero: block sizes from one warp to the largest (every one must
// launch: a kernel past 64 registers cannot take blocks of 1,024), frames that end in a part-full
// block, boxes on both sides of the origin and far from it, cube and tight boxes.
TEST(DeviceGeometry, BoxKernelsFoldTheHostsExtent) {
  SKIP_WITHOUT_DEVICE();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneGeometry geometry;
  geometry.meshes.resize(2);
  for (std::size_t m = 0; m < geometry.meshes.size(); ++m)
    for (std::size_t t = 0; t < 3 + 5 * m; ++t) {
      Triangle<double> tri;
      for (int v = 0; v < 3; ++v)
        for (int c = 0; c < 3; ++c) tri.v[v][c] = uniform(seed, 100 * m + t, 3 * v + c) - 0.5;
      geometry.meshes[m].push_back(tri);
    }
  for (uint32_t n : {1u, 31u, 1000u, 5000u}) {
    geometry.object_mesh.assign(n, 0);
    std::vector<Pose> poses(n);
    for (uint32_t i = 0; i < n; ++i) {
      geometry.object_mesh[i] = i % 3 == 0 ? 1 : 0;
      const double reach = i % 97 == 0 ? 1e6 : 1e3;
      // A few boxes thousands of times the others' size: the plan that leaves large boxes out does.
      const double scale = i % 997 == 5 ? 3000 : 0.5 + uniform(seed, i, 10);
      poses[i] = make_similarity_pose(
          Mat3<double>::identity(), scale,
          {reach * (2 * uniform(seed, i, 11) - 1), reach * (2 * uniform(seed, i, 12) - 1), 100 * uniform(seed, i, 13)});
    }
    for (BoundsKind kind : {BoundsKind::Cube, BoundsKind::Tight}) {
      gpu::DeviceScene scene(geometry, kind);
      gpu::LaunchTally tally;
      scene.poses().stage_and_upload(poses, nullptr, tally);
      gpu::DeviceBuffer<gpu::ReducedExtent> extent(1), planned(1);
      gpu::DeviceBuffer<CellPlan> plan(1);
      gpu::DeviceBuffer<unsigned long long> count(1);
      // An extent with a plan is zeroed once, before the first frame; each frame leaves it zeroed.
      COLLIDE_CUDA_CHECK(cudaMemset(planned.data(), 0, sizeof(gpu::ReducedExtent)));
      for (int block : {32, 96, 256, kMaxBlockSize}) {
        SCOPED_TRACE("n " + std::to_string(n) + ", block " + std::to_string(block) +
                     (kind == BoundsKind::Cube ? ", cube boxes" : ", tight boxes"));
        // The extent alone (no plan): kept for the kernels after, and the pair count zeroed.
        COLLIDE_CUDA_CHECK(cudaMemset(count.data(), 0xff, sizeof(unsigned long long)));
        scene.compute_boxes(nullptr, block, tally, scene.poses().data(), {extent.data(), nullptr, -1}, count.data());
        COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
        std::vector<Aabb> boxes(n);
        gpu::ReducedExtent folded;
        unsigned long long pairs_counted = 1;
        COLLIDE_CUDA_CHECK(cudaMemcpy(boxes.data(), scene.boxes(), n * sizeof(Aabb), cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(&folded, extent.data(), sizeof folded, cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(&pairs_counted, count.data(), sizeof pairs_counted, cudaMemcpyDeviceToHost));
        EXPECT_EQ(pairs_counted, 0u);
        const FrameExtent host = frame_extent(boxes.data(), n);
        for (int k = 0; k < 3; ++k) {
          EXPECT_EQ(gpu::unordered(~folded.not_lo[k]), host.lo[k]) << "axis " << k;
          EXPECT_EQ(gpu::unordered(folded.hi[k]), host.hi[k]) << "axis " << k;
          EXPECT_EQ(gpu::unordered(folded.extent[k]), host.extent[k]) << "axis " << k;
          // The sums in another order: equal up to their rounding (n u of the sum of magnitudes).
          double magnitude = 0, magnitude_sq = 0;
          for (const Aabb& b : boxes) {
            const double centre = 0.5 * (b.lo[k] + b.hi[k]);
            magnitude += std::fabs(centre);
            magnitude_sq += centre * centre;
          }
          EXPECT_NEAR(folded.sum[k], host.sum[k], 1e-12 * magnitude) << "axis " << k;
          EXPECT_NEAR(folded.sum_sq[k], host.sum_sq[k], 1e-12 * magnitude_sq) << "axis " << k;
        }
        // With the plan, two frames in a row: the same plan each time, the extent left zeroed.
        const CellPlan expected = plan_cells(host, n, -1);
        for (int frame = 0; frame < 2; ++frame) {
          SCOPED_TRACE("planned frame " + std::to_string(frame));
          scene.compute_boxes(nullptr, block, tally, scene.poses().data(), {planned.data(), plan.data(), -1});
          COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
          CellPlan device_plan;
          gpu::ReducedExtent left;
          COLLIDE_CUDA_CHECK(cudaMemcpy(&device_plan, plan.data(), sizeof device_plan, cudaMemcpyDeviceToHost));
          COLLIDE_CUDA_CHECK(cudaMemcpy(&left, planned.data(), sizeof left, cudaMemcpyDeviceToHost));
          EXPECT_EQ(device_plan.axis, expected.axis);
          for (int w = 0; w < 2; ++w) {
            EXPECT_EQ(device_plan.cells[w], expected.cells[w]);
            EXPECT_EQ(device_plan.inverse_cell[w], expected.inverse_cell[w]);
          }
          for (int k = 0; k < 3; ++k) EXPECT_EQ(device_plan.origin[k], expected.origin[k]);
          EXPECT_EQ(device_plan.reach, expected.reach);
          const auto* bytes = reinterpret_cast<const unsigned char*>(&left);
          EXPECT_TRUE(std::all_of(bytes, bytes + sizeof left, [](unsigned char b) { return b == 0; }))
              << "the extent is not left zeroed for the next frame";
        }
        // With the size classes counted: the host's choice of the boxes left out, and its plan.
        uint32_t bins[cells::kSizeBins] = {};
        for (const Aabb& b : boxes) ++bins[cells::size_bin(b)];
        const LargeBoxPolicy policy{};
        const LargeBoxes large = large_boxes(bins, n, host, policy);
        if (n >= 5000) EXPECT_GT(large.count, 0u) << "the few large boxes are not left out";
        const CellPlan expected_apart = plan_cells(host, n, -1, large);
        gpu::ExtentTarget apart{planned.data(), plan.data(), -1};
        apart.large_apart = true;
        apart.large = policy;
        scene.compute_boxes(nullptr, block, tally, scene.poses().data(), apart);
        COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
        CellPlan device_plan;
        COLLIDE_CUDA_CHECK(cudaMemcpy(&device_plan, plan.data(), sizeof device_plan, cudaMemcpyDeviceToHost));
        EXPECT_EQ(device_plan.large_count, expected_apart.large_count);
        EXPECT_EQ(device_plan.large_from_bin, expected_apart.large_from_bin);
        for (int w = 0; w < 2; ++w) EXPECT_EQ(device_plan.width[w], expected_apart.width[w]);
        EXPECT_EQ(device_plan.reach, expected_apart.reach);
      }
    }
  }
}

// Keying in the box kernels (ExtentTarget::key_plan): the first frame has no plan to key by, so it
// sweeps by its own plan with rekey set and leaves that plan for the next; the next keys every box
// by it and sweeps by it with its own reach; boxes grown past its columns are keyed again, by
// their own plan. Cube and tight boxes, blocks from one warp to the largest.
TEST(DeviceGeometry, BoxKernelsKeyByTheLastFramesPlan) {
  SKIP_WITHOUT_DEVICE();
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  SceneGeometry geometry;
  geometry.meshes = {make_cube(0.5)};
  const uint32_t n = 5000;
  geometry.object_mesh.assign(n, 0);
  // Frames 0 and 1: the same boxes; frame 2: boxes 200 times the size, far wider than a column.
  const auto poses_of = [&](double scale) {
    std::vector<Pose> poses(n);
    for (uint32_t i = 0; i < n; ++i)
      poses[i] =
          make_similarity_pose(Mat3<double>::identity(), scale * (0.5 + uniform(seed, i, 0)),
                               {300 * uniform(seed, i, 1), 200 * uniform(seed, i, 2), 100 * uniform(seed, i, 3) - 50});
    return poses;
  };
  const std::vector<Pose> frames[3] = {poses_of(1), poses_of(1), poses_of(200)};
  for (BoundsKind kind : {BoundsKind::Cube, BoundsKind::Tight})
    for (int block : {32, 256, kMaxBlockSize}) {
      SCOPED_TRACE(std::string(kind == BoundsKind::Cube ? "cube" : "tight") + " boxes, block " + std::to_string(block));
      gpu::DeviceScene scene(geometry, kind);
      gpu::DeviceBuffer<gpu::ReducedExtent> extent(1);
      gpu::DeviceBuffer<CellPlan> plan(1), key_plan(1);
      gpu::DeviceBuffer<uint32_t> keys(n), ids(n);
      COLLIDE_CUDA_CHECK(cudaMemset(extent.data(), 0, sizeof(gpu::ReducedExtent)));
      COLLIDE_CUDA_CHECK(cudaMemset(key_plan.data(), 0, sizeof(CellPlan)));
      CellPlan last_plan{};
      for (int frame = 0; frame < 3; ++frame) {
        SCOPED_TRACE("frame " + std::to_string(frame));
        COLLIDE_CUDA_CHECK(cudaMemset(keys.data(), 0xff, n * sizeof(uint32_t)));
        COLLIDE_CUDA_CHECK(cudaMemset(ids.data(), 0xff, n * sizeof(uint32_t)));
        gpu::LaunchTally tally;
        scene.poses().stage_and_upload(frames[frame], nullptr, tally);
        scene.compute_boxes(nullptr, block, tally, scene.poses().data(),
                            {extent.data(), plan.data(), -1, key_plan.data(), keys.data(), ids.data()});
        COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
        std::vector<Aabb> boxes(n);
        std::vector<uint32_t> got_keys(n), got_ids(n);
        CellPlan swept, next;
        COLLIDE_CUDA_CHECK(cudaMemcpy(boxes.data(), scene.boxes(), n * sizeof(Aabb), cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(got_keys.data(), keys.data(), n * sizeof(uint32_t), cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(got_ids.data(), ids.data(), n * sizeof(uint32_t), cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(&swept, plan.data(), sizeof swept, cudaMemcpyDeviceToHost));
        COLLIDE_CUDA_CHECK(cudaMemcpy(&next, key_plan.data(), sizeof next, cudaMemcpyDeviceToHost));
        const FrameExtent host = frame_extent(boxes.data(), n);
        const CellPlan own = plan_cells(host, n, -1);
        // This frame's plan is the next frame's key plan.
        EXPECT_EQ(next.axis, own.axis);
        EXPECT_EQ(next.x_scale, own.x_scale);
        for (int w = 0; w < 2; ++w) EXPECT_EQ(next.width[w], own.width[w]);
        const bool kept = frame == 1;  // frame 0 has no plan before it; frame 2's boxes outgrow frame 1's
        if (frame == 2) ASSERT_FALSE(plan_fits(last_plan, host)) << "the grown boxes must not fit the columns";
        if (frame == 1) ASSERT_TRUE(plan_fits(last_plan, host));
        const CellPlan& keyed_by = kept ? last_plan : own;
        EXPECT_EQ(swept.rekey, kept ? 0u : 1u);
        EXPECT_EQ(swept.axis, keyed_by.axis);
        EXPECT_EQ(swept.x_bits, keyed_by.x_bits);
        EXPECT_EQ(swept.x_scale, keyed_by.x_scale);
        for (int k = 0; k < 3; ++k) EXPECT_EQ(swept.origin[k], keyed_by.origin[k]);
        for (int w = 0; w < 2; ++w) EXPECT_EQ(swept.cells[w], keyed_by.cells[w]);
        EXPECT_EQ(swept.reach, host.extent[swept.axis]) << "this frame's reach";
        // Keys where there was a plan to key by (frame 0's are left to rekey_cells), by that plan.
        for (uint32_t i = 0; i < n; ++i) {
          if (frame == 0) {
            ASSERT_EQ(got_keys[i], 0xffffffffu) << "object " << i;
            continue;
          }
          ASSERT_EQ(got_ids[i], i);
          ASSERT_EQ(got_keys[i], cell_sweep_key(last_plan, boxes[i])) << "object " << i;
        }
        last_plan = own;
      }
    }
}

// A kernel that lets its dependent start at once, then writes slowly: values[i] = i + 1.
__global__ void write_late(uint32_t* values, uint32_t n) {
  gpu::let_next_kernel_start();
  for (int k = 0; k < 4; ++k) __nanosleep(50000);  // about 0.2 ms
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n) values[i] = i + 1;
}

// Counts the values that write_late has not written (yet).
__global__ void count_unwritten(const uint32_t* values, uint32_t n, bool wait, unsigned* unwritten) {
  if (wait) gpu::wait_for_previous_kernel();
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i < n && values[i] != i + 1) atomicAdd(unwritten, 1u);
}

// launch_dependent starts a kernel before the one it follows has finished, on a stream and in a
// captured graph; wait_for_previous_kernel then sees every write of that one.
TEST(DeviceGeometry, DependentLaunchesSeeThePreviousKernelsWrites) {
  SKIP_WITHOUT_DEVICE();
  constexpr uint32_t n = 64 * 256;  // resident at once: every block calls let_next_kernel_start soon
  gpu::DeviceBuffer<uint32_t> values(n);
  gpu::DeviceBuffer<unsigned> unwritten(1);
  gpu::Stream stream;
  gpu::LaunchTally tally;
  const auto unwritten_after = [&](bool wait, bool graph) {
    COLLIDE_CUDA_CHECK(cudaMemset(values.data(), 0, n * sizeof(uint32_t)));
    COLLIDE_CUDA_CHECK(cudaMemset(unwritten.data(), 0, sizeof(unsigned)));
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());
    const auto queue = [&] {
      gpu::launch_items(n, 256, 0, stream, tally, write_late, values.data(), n);
      gpu::launch_dependent(n, 256, 0, stream, tally, count_unwritten, values.data(), n, wait, unwritten.data());
    };
    gpu::FrameGraph frame;  // destroyed after the synchronization below
    if (graph) frame.launch(stream, 1, queue);
    else queue();
    COLLIDE_CUDA_CHECK(cudaStreamSynchronize(stream));
    unsigned host = 0;
    COLLIDE_CUDA_CHECK(cudaMemcpy(&host, unwritten.data(), sizeof host, cudaMemcpyDeviceToHost));
    return host;
  };
  for (bool graph : {false, true}) {
    EXPECT_EQ(unwritten_after(true, graph), 0u) << (graph ? "graph" : "stream");
    // Without the wait the dependent reads before the writes: it did start early. (A sanitizer
    // may serialize the launches.)
    if (!test::sanitizing()) EXPECT_GT(unwritten_after(false, graph), 0u) << (graph ? "graph" : "stream");
  }
}

// The staging of a frame's poses (host only, no GPU needed): every pose as the device reads it,
// on every core for large frames, the same as one pose at a time.
TEST(PoseStaging, EveryCoreWritesWhatOneWould) {
  for (std::size_t n : {std::size_t(1000), std::size_t(200000)}) {
    std::vector<Pose> poses(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double s = 0.5 + uniform(3, i, 0);
      poses[i] = make_similarity_pose(Mat3<double>::identity(), s, {double(i), uniform(3, i, 1), 0});
      if (i % 7 == 0) poses[i].similarity = false;  // its scale must read as 0
    }
    std::vector<gpu::DevicePose> staged(n);
    gpu::stage_poses(poses, staged.data());
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(staged[i].affine.translation.x, poses[i].affine.translation.x) << i;
      ASSERT_EQ(staged[i].affine.linear(0, 0), poses[i].affine.linear(0, 0)) << i;
      ASSERT_EQ(staged[i].stretch, poses[i].stretch) << i;
      ASSERT_EQ(staged[i].scale, poses[i].similarity ? poses[i].scale : 0.0) << i;
    }
  }
}

// The rigid forms of a pose (host only): a quaternion, a translation and a scale, rebuilt into the
// device's pose within the rounding of the form (double: a few ulps of the scale; float: float's
// precision of the rotation and of the translation), the same on every core as on one; a mirror
// image or a pose that is no similarity is refused, and with it its slice and the slices after.
TEST(PoseStaging, RigidFormsRebuildTheirPosesWithinTheirRounding) {
  const std::size_t n = 3 * gpu::kPoseSlice + 1000;
  std::vector<Pose> poses(n);
  for (std::size_t i = 0; i < n; ++i)
    poses[i] = make_similarity_pose(random_rotation(5, i), 0.25 + 4 * uniform(5, i, 0),
                                    {1000 * uniform(5, i, 1) - 500, uniform(5, i, 2), -3e4 * uniform(5, i, 3)});
  for (PoseUpload form : {PoseUpload::Rigid, PoseUpload::RigidFloat}) {
    SCOPED_TRACE(std::string(to_string(form)));
    const double rotation_error = form == PoseUpload::Rigid ? 1e-15 : 2e-7;
    const std::vector<gpu::DevicePose> rebuilt = gpu::device_poses_of(poses, form);
    for (std::size_t i = 0; i < n; ++i) {
      const Pose& p = poses[i];
      const gpu::DevicePose& d = rebuilt[i];
      ASSERT_EQ(d.scale, d.stretch) << i;
      ASSERT_NEAR(d.scale, p.scale, rotation_error * p.scale) << i;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c)
          ASSERT_NEAR(d.affine.linear(r, c), p.affine.linear(r, c), 4 * rotation_error * p.scale) << i;
        ASSERT_NEAR(d.affine.translation[r], p.affine.translation[r],
                    form == PoseUpload::Rigid ? 0.0 : 6e-8 * std::fabs(p.affine.translation[r]))
            << i;
      }
    }
    // Every core writes what one would.
    std::vector<gpu::RigidPose<double>> all(n), one(1);
    ASSERT_TRUE(gpu::stage_rigid_poses(std::span<const Pose>(poses), all.data()));
    for (std::size_t i = 0; i < n; i += 997) {
      ASSERT_TRUE(gpu::stage_rigid_poses(std::span<const Pose>(&poses[i], 1), one.data()));
      ASSERT_EQ(std::memcmp(&one[0], &all[i], sizeof one[0]), 0) << i;
    }
    // A mirror image in the second slice, a shear in the third: the first slice goes up rigid, the
    // rest as they are.
    for (const bool shear : {false, true}) {
      std::vector<Pose> mixed = poses;
      const std::size_t odd = (shear ? 2 : 1) * gpu::kPoseSlice + 17;
      if (shear) {
        mixed[odd].affine.linear.row[0].y += 0.5;
        mixed[odd].similarity = false;
        mixed[odd].scale = 0;
      } else {
        mixed[odd].affine.linear = -1.0 * mixed[odd].affine.linear;
      }
      const std::vector<gpu::DevicePose> got = gpu::device_poses_of(mixed, form);
      std::vector<gpu::DevicePose> as_they_are(n);
      gpu::stage_poses(mixed, as_they_are.data());
      for (std::size_t i : {std::size_t(0), gpu::kPoseSlice - 1, gpu::kPoseSlice, odd, n - 1}) {
        const bool rigid = i < (odd / gpu::kPoseSlice) * gpu::kPoseSlice;
        const gpu::DevicePose& expected = rigid ? rebuilt[i] : as_they_are[i];
        EXPECT_EQ(std::memcmp(&got[i], &expected, sizeof got[i]), 0) << (shear ? "shear, " : "mirror, ") << i;
      }
    }
  }
  // Affine: the poses as they are.
  const std::vector<gpu::DevicePose> affine = gpu::device_poses_of(poses, PoseUpload::Affine);
  std::vector<gpu::DevicePose> staged(n);
  gpu::stage_poses(poses, staged.data());
  EXPECT_EQ(std::memcmp(affine.data(), staged.data(), n * sizeof staged[0]), 0);
}

// The hint names what a user can change; no device is needed to check it.
TEST(CudaCheck, ALaunchOutOfResourcesSaysToUseSmallerBlocks) {
  const auto message_of = [](cudaError_t status) {
    try {
      COLLIDE_CUDA_CHECK(status);
    } catch (const CudaError& e) {
      return std::string(e.what());
    }
    return std::string("no error thrown");
  };
  const std::string too_many = message_of(cudaErrorLaunchOutOfResources);
  EXPECT_NE(too_many.find("cudaErrorLaunchOutOfResources"), std::string::npos) << too_many;
  EXPECT_NE(too_many.find("use a smaller --block-size"), std::string::npos) << too_many;
  const std::string out_of_memory = message_of(cudaErrorMemoryAllocation);
  EXPECT_NE(out_of_memory.find("cudaErrorMemoryAllocation"), std::string::npos) << out_of_memory;
  EXPECT_EQ(out_of_memory.find("--block-size"), std::string::npos) << out_of_memory;
  EXPECT_EQ(message_of(cudaSuccess), "no error thrown");
}

}  // namespace
}  // namespace collide
