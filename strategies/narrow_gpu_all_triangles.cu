// narrow `gpu-all-triangles`: one thread per candidate pair tests every triangle pair (the same
// first_contact as the CPU's all-triangles) until the first contact: for the seed's small meshes
// of 8 and 24 triangles, where a tree walk costs more than it saves. Any invertible pose.
//
// Precisions: float and double; `conservative` is double with the CPU's error bound (the same
// slack from the same double arithmetic, so the same answers); `filtered` and `exact` run the
// conservative test here and hand only the pairs it could not prove apart to the CPU's filtered
// all-triangles (exact predicates on the host), so their answers are the oracle's.
#include <vector>

#include "gpu/gpu_narrow_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::NarrowFrame;

template <class T>
__global__ void every_triangle(NarrowFrame f, const Triangle<T>* triangles, const uint32_t* mesh_first,
                               const uint32_t* mesh_count, TriTest test, gpu::PairSink hits, gpu::NarrowTally* tally) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  uint64_t tests = 0;
  if (k < f.count) {
    const Pair p = f.pairs[k];
    const uint32_t ma = f.object_mesh[p.i], mb = f.object_mesh[p.j];
    if (first_contact(triangles + mesh_first[ma], mesh_count[ma], triangles + mesh_first[mb], mesh_count[mb],
                      cast<T>(gpu::pair_relative_affine(f, p)), test, tests, T(gpu::pair_triangle_slack(f, p))))
      hits.push(p);
  }
  gpu::tally_work(tally, 0, tests, tests, k < f.count);
}

template <class T>
class GpuAllTriangles final : public gpu::GpuNarrowPhase {
 public:
  using GpuNarrowPhase::GpuNarrowPhase;

 protected:
  void prepare_meshes(const SceneGeometry& geometry) override {
    std::vector<Triangle<T>> triangles;
    std::vector<uint32_t> first, count;
    for (const Mesh& mesh : geometry.meshes) {
      first.push_back(uint32_t(triangles.size()));
      count.push_back(uint32_t(mesh.size()));
      for (const auto& t : mesh) triangles.push_back(cast<T>(t));
    }
    triangles_.upload(triangles.data(), triangles.size(), nullptr);
    mesh_first_.upload(first.data(), first.size(), nullptr);
    mesh_count_.upload(count.data(), count.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // the host vectors go out of scope
  }
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    launch(frame.count, 0, every_triangle<T>, frame, triangles_.data(), mesh_first_.data(), mesh_count_.data(),
           options_.triangle_test, hits, tally);
  }

 private:
  gpu::DeviceBuffer<Triangle<T>> triangles_;
  gpu::DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options) {
  gpu::require_device("gpu-all-triangles");
  return gpu::make_in_precision<GpuAllTriangles>(options, "all-triangles");
}

}  // namespace collide
