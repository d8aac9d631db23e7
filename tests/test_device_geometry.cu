// The geometry headers compiled for the device give the host's answers bit for bit: the same
// source, and one contraction policy (no FMA) on both sides. Also the host side of the CUDA
// helpers, which needs no GPU: the staging of poses and the message of a failed CUDA call.
#include <gtest/gtest.h>

#include <vector>

#include "collide/cuda_check.hpp"
#include "collide/obb.hpp"
#include "collide/pose.hpp"
#include "collide/random.hpp"
#include "collide/tri_tri.hpp"
#include "strategies/gpu/device_pose.hpp"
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

#define SKIP_WITHOUT_DEVICE()                              \
  do {                                                     \
    std::string why;                                       \
    if (!cuda_device_available(why)) GTEST_SKIP() << why;  \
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
