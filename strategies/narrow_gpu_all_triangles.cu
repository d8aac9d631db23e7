// narrow `gpu-all-triangles`: one thread per candidate pair tests every triangle pair (the same
// first_contact as the CPU's all-triangles) until the first contact: for the seed's small meshes
// of 8 and 24 triangles, where a tree walk costs more than it saves. Any invertible pose.
//
// Precisions: float and double; `conservative` is double with the CPU's error bound (the same
// slack from the same double arithmetic, so the same answers); `filtered` and `exact` run the
// conservative test here in float (with float's bound) and hand only the pairs it could not prove
// apart to the CPU's filtered all-triangles (float, double, then exact predicates on the host), so
// their answers are the oracle's. `--frame world`
// (float and double) moves both triangles into world coordinates in double, then rounds them, as
// the CPU's all-triangles does in that frame.
#include <vector>

#include "gpu/gpu_narrow_phase.cuh"
#include "gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::NarrowFrame;

template <class T>
__global__ void every_triangle(NarrowFrame f, const Triangle<T>* triangles, const TriangleBox<T>* mesh_box,
                               const uint32_t* mesh_first, const uint32_t* mesh_count, TriTest test, gpu::PairSink hits,
                               gpu::NarrowTally* tally) {
  gpu::ThreadWork work;
  gpu::for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    const uint32_t ma = f.object_mesh[p.i], mb = f.object_mesh[p.j];
    uint64_t tests = 0;
    if (first_contact_in_box(mesh_box[ma], triangles + mesh_first[ma], mesh_count[ma], triangles + mesh_first[mb],
                             mesh_count[mb], cast<T>(gpu::pair_relative_affine(f, p)), test, tests,
                             T(gpu::pair_triangle_slack<T>(f, p))))
      hits.push(p);
    work.add(0, tests, true);
  });
  work.tally(tally);
}

/// A warp a pair, for frames too small to fill the card one thread a pair: each lane takes b's
/// triangles lane, lane + 32, ..., moves and boxes it once (a box outside a's mesh settles the
/// lane's row) and tests it against each of a's; the warp stops at the first of a's rows where any
/// lane found a contact. The same tests as every_triangle, so the same answers; a few more of them
/// are made, where lanes finish their row past a contact.
template <class T>
__global__ void every_triangle_by_warp(NarrowFrame f, const Triangle<T>* triangles, const TriangleBox<T>* mesh_box,
                                       const uint32_t* mesh_first, const uint32_t* mesh_count, TriTest test,
                                       gpu::PairSink hits, gpu::NarrowTally* tally) {
  const uint32_t lane = threadIdx.x & 31;
  gpu::ThreadWork work;  // the warp's, on lane 0
  gpu::for_each_candidate<32>(f, [&](uint32_t, Pair p) {
    const uint32_t ma = f.object_mesh[p.i], mb = f.object_mesh[p.j];
    const Triangle<T>* a = triangles + mesh_first[ma];
    const Triangle<T>* b = triangles + mesh_first[mb];
    const uint32_t na = mesh_count[ma], nb = mesh_count[mb];
    const Affine<T> b_in_a = cast<T>(gpu::pair_relative_affine(f, p));
    const T slack = T(gpu::pair_triangle_slack<T>(f, p));
    unsigned long long tests = 0;
    bool contact = false;
    const TriangleBox<T> a_all = mesh_box[ma];
    for (uint32_t first = 0; first < nb && !contact; first += 32) {
      bool mine = first + lane < nb;
      Triangle<T> moved{};
      if (mine) moved = b_in_a.apply(b[first + lane]);
      const TriangleBox<T> moved_box(moved);
      if (mine && boxes_apart(a_all, moved_box, slack)) {
        tests += na;
        mine = false;
      }
      for (uint32_t i = 0; i < na; ++i) {
        bool hit = false;
        if (mine) {
          ++tests;
          hit = !boxes_apart(TriangleBox<T>(a[i]), moved_box, slack) && full_triangle_contact(a[i], moved, test, slack);
        }
        if (__any_sync(0xffffffffu, hit)) {
          contact = true;
          break;
        }
      }
    }
    const unsigned long long warp_tests = gpu::warp_sum(tests);
    if (lane == 0) {
      if (contact) hits.push(p);
      work.add(0, warp_tests, true);
    }
  });
  work.tally(tally);
}

/// The world frame: every triangle moved by its object's pose in double, then rounded to T. a's
/// triangles are moved again for each of b's (a thread has no room for a's moved mesh): about a
/// fifth more arithmetic than the object frame, for a study mode.
template <class T>
__global__ void every_triangle_in_world(NarrowFrame f, const Triangle<double>* triangles, const uint32_t* mesh_first,
                                        const uint32_t* mesh_count, TriTest test, gpu::PairSink hits,
                                        gpu::NarrowTally* tally) {
  gpu::ThreadWork work;
  gpu::for_each_candidate<1>(f, [&](uint32_t, Pair p) {
    const Triangle<double>* a = triangles + mesh_first[f.object_mesh[p.i]];
    const Triangle<double>* b = triangles + mesh_first[f.object_mesh[p.j]];
    const uint32_t na = mesh_count[f.object_mesh[p.i]], nb = mesh_count[f.object_mesh[p.j]];
    const Affine<double>& pa = f.poses[p.i].affine;
    const Affine<double>& pb = f.poses[p.j].affine;
    uint64_t tests = 0;
    bool contact = false;
    for (uint32_t j = 0; j < nb && !contact; ++j) {
      const Triangle<T> bw = cast<T>(pb.apply(b[j]));
      for (uint32_t i = 0; i < na && !contact; ++i) {
        ++tests;
        contact = triangles_intersect(test, cast<T>(pa.apply(a[i])), bw);
      }
    }
    if (contact) hits.push(p);
    work.add(0, tests, true);
  });
  work.tally(tally);
}

template <class T>
class GpuAllTriangles final : public gpu::GpuNarrowPhase {
 public:
  explicit GpuAllTriangles(const StrategyOptions& options)
      : GpuNarrowPhase(options), resident_threads_(gpu::resident_threads()) {}

 protected:
  void prepare_meshes(const SceneGeometry& geometry) override {
    std::vector<Triangle<T>> triangles;
    std::vector<Triangle<double>> model;  // the world frame moves the model triangles in double
    std::vector<uint32_t> first, count;
    std::vector<TriangleBox<T>> boxes;
    for (const Mesh& mesh : geometry.meshes) {
      first.push_back(uint32_t(triangles.size()));
      count.push_back(uint32_t(mesh.size()));
      for (const auto& t : mesh) triangles.push_back(cast<T>(t));
      // The host's box of the same T triangles (min and max round nothing): the same rows settled.
      boxes.push_back(mesh.empty() ? TriangleBox<T>(Triangle<T>{})
                                   : box_of(triangles.data() + first.back(), uint32_t(mesh.size())));
      if (world()) model.insert(model.end(), mesh.begin(), mesh.end());
    }
    triangles_.upload(triangles.data(), triangles.size(), nullptr);
    mesh_box_.upload(boxes.data(), boxes.size(), nullptr);
    if (world()) model_.upload(model.data(), model.size(), nullptr);
    mesh_first_.upload(first.data(), first.size(), nullptr);
    mesh_count_.upload(count.data(), count.size(), nullptr);
    COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // the host vectors go out of scope
  }
  void detect(const NarrowFrame& frame, gpu::PairSink hits, gpu::NarrowTally* tally, gpu::DeferSink) override {
    if (world())
      launch(frame.launch_count, 0, every_triangle_in_world<T>, frame, model_.data(), mesh_first_.data(), mesh_count_.data(),
             options_.triangle_test, hits, tally);
    else if (std::size_t(frame.launch_count) * 32 <= 4 * resident_threads_)
      launch(std::size_t(frame.launch_count) * 32, 0, every_triangle_by_warp<T>, frame, triangles_.data(),
             mesh_box_.data(), mesh_first_.data(), mesh_count_.data(), options_.triangle_test, hits, tally);
    else
      launch(frame.launch_count, 0, every_triangle<T>, frame, triangles_.data(), mesh_box_.data(), mesh_first_.data(),
             mesh_count_.data(), options_.triangle_test, hits, tally);
  }

 private:
  bool world() const { return options_.frame == Frame::World; }
  // Below a few times the threads the card holds at once, a thread a pair leaves it idle and each
  // pair's 576 tests (24 x 24) in a row set the frame's time: a warp a pair then.
  const std::size_t resident_threads_;
  gpu::DeviceBuffer<Triangle<double>> model_;
  gpu::DeviceBuffer<Triangle<T>> triangles_;
  gpu::DeviceBuffer<TriangleBox<T>> mesh_box_;  // each mesh's box: a row of b's triangles outside it is settled at once
  gpu::DeviceBuffer<uint32_t> mesh_first_, mesh_count_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_gpu_all_triangles(const StrategyOptions& options) {
  gpu::require_device("gpu-all-triangles");
  if (options.frame == Frame::World && options.precision != Precision::Float && options.precision != Precision::Double)
    throw UnsupportedError("the world frame is for float and double, not " + std::string(to_string(options.precision)));
  return gpu::make_in_precision<GpuAllTriangles>(options, "all-triangles", /*float_stage=*/true);
}

}  // namespace collide
