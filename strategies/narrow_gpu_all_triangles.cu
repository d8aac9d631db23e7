// narrow `gpu-all-triangles`: one thread per candidate pair tests every triangle pair (the same
// first_contact as the CPU's all-triangles) until the first contact: for the seed's small meshes
// of 8 and 24 triangles, where a tree walk costs more than it saves. Any invertible pose.
//
// Precisions: float and double; `conservative` is double with the CPU's error bound (the same
// slack from the same double arithmetic, so the same answers); `filtered` runs the conservative
// test here and hands only the pairs it could not prove apart to the CPU's filtered all-triangles
// (exact predicates on the host), so its answers are the oracle's. `exact` on this strategy is that
// same path: exact predicates exist on the host only, and a pair the bound proves apart needs none.
#include <vector>

#include "collide/error_bound.hpp"
#include "cpu_strategies.hpp"
#include "gpu/gpu_narrow_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::NarrowFrame;

/// `mesh_radius` (the largest absolute coordinate of each mesh) is given in the conservative
/// mode only: then each pair's test is widened by its error bound.
template <class T>
__global__ void every_triangle(NarrowFrame f, const Triangle<T>* triangles, const uint32_t* mesh_first,
                               const uint32_t* mesh_count, const double* mesh_radius, TriTest test, gpu::PairSink hits,
                               gpu::NarrowTally* tally) {
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  uint64_t tests = 0;
  if (k < f.count) {
    const Pair p = f.pairs[k];
    const uint32_t ma = f.object_mesh[p.i], mb = f.object_mesh[p.j];
    const gpu::DevicePose& pa = f.poses[p.i];
    const T slack = mesh_radius ? T(conservative_slack(pa.affine, pa.scale, f.poses[p.j].affine, mesh_radius[ma],
                                                       mesh_radius[mb]))
                                : T(0);
    if (first_contact(triangles + mesh_first[ma], mesh_count[ma], triangles + mesh_first[mb], mesh_count[mb],
                      cast<T>(gpu::pair_relative_affine(f, p)), test, tests, slack))
      hits.push(p);
  }
  gpu::tally_work(tally, 0, tests, tests, k < f.count);
}

template <class T>
class GpuAllTriangles final : public gpu::GpuNarrowPhase {
 public:
  explicit GpuAllTriangles(const StrategyOptions& options, bool conservative = false)
      : GpuNarrowPhase(options), conservative_(conservative) {}

 protected:
  void prepare_meshes(const SceneGeometry& geometry) override {
    std::vector<Triangle<T>> triangles;
    std::vector<uint32_t> first, count;
    std::vector<double> radius;
    for (const Mesh& mesh : geometry.meshes) {
      first.push_back(uint32_t(triangles.size()));
      count.push_back(uint32_t(mesh.size()));
      double largest = 0;
      for (const auto& t : mesh) {
        triangles.push_back(cast<T>(t));
        for (const auto& v : t.v) largest = std::fmax(largest, max_abs(v));
      }
      radius.push_back(largest);
    }
    triangles_.upload(triangles.data(), triangles.size(), nullptr);
    mesh_first_.upload(first.data(), first.size(), nullptr);
    mesh_count_.upload(count.data(), count.size(), nullptr);
    if (conservative_) mesh_radius_.upload(radius.data(), radius.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // the host vectors go out of scope
  }
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    launch(frame.count, 0, every_triangle<T>, frame, triangles_.data(), mesh_first_.data(), mesh_count_.data(),
           conservative_ ? mesh_radius_.data() : nullptr, options_.triangle_test, hits, tally);
  }

 private:
  bool conservative_;
  gpu::DeviceBuffer<Triangle<T>> triangles_;
  gpu::DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
  gpu::DeviceBuffer<double> mesh_radius_;
};

/// `filtered` (and `exact`): the conservative test on the device decides every pair it proves
/// apart; the host's filtered all-triangles decides the rest with exact predicates.
class GpuFilteredAllTriangles final : public NarrowPhase {
 public:
  explicit GpuFilteredAllTriangles(const StrategyOptions& options) : device_(options, true) {
    StrategyOptions host = options;
    host.precision = Precision::Filtered;
    host_ = make_all_triangles(host);
  }
  void prepare(const SceneGeometry& geometry) override {
    device_.prepare(geometry);
    host_->prepare(geometry);
  }
  void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    device_.collide(poses, candidates, undecided_);
    host_->collide(poses, undecided_, out);
  }
  bool takes_device_pairs() const override { return true; }
  void collide_device(const DeviceCandidates& candidates, std::vector<Pair>& out) override {
    device_.collide_device(candidates, undecided_);
    host_->collide(candidates.host_poses, undecided_, out);
  }
  /// The device's work; escalated_tests are the host's exact predicate calls.
  NarrowCounters counters() const override {
    NarrowCounters c = device_.counters();
    c.escalated_tests = host_->counters().escalated_tests;
    return c;
  }
  std::optional<DeviceProfile> last_profile() const override { return device_.last_profile(); }

 private:
  GpuAllTriangles<double> device_;
  std::unique_ptr<NarrowPhase> host_;
  std::vector<Pair> undecided_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options) {
  gpu::require_device("gpu-all-triangles");
  switch (options.precision) {
    case Precision::Conservative: return std::make_unique<GpuAllTriangles<double>>(options, true);
    case Precision::Filtered:
    case Precision::Exact: return std::make_unique<GpuFilteredAllTriangles>(options);
    default: return gpu::make_in_precision<GpuAllTriangles>(options);
  }
}

}  // namespace collide
