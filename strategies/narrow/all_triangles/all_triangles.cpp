// narrow `all-triangles`: every triangle pair of each candidate, the reference for the narrow phase.
// It works in the first object's model frame through the general inverse, and intersection is
// invariant under invertible affine maps, so it is exact for any pose, sheared ones included. The
// candidates are spread over threads (--threads); the hits come in candidate order for any count.
#include <cmath>

#include "collide/bounds.hpp"
#include "collide/error.hpp"
#include "collide/error_bound.hpp"
#include "collide/exact.hpp"
#include "collide/leaf_test.hpp"
#include "collide/pose.hpp"
#include "strategies/cpu_strategies.hpp"
#include "strategies/narrow/all_triangles/leaf_meshes.hpp"
#include "strategies/parallel.hpp"

namespace collide {
namespace {

/// A mesh moved by a pose in double (as the scene defines it), rounded to T.
template <class T>
void moved(const Affine<double>& pose, const Mesh& mesh, std::vector<Triangle<T>>& out) {
  out.clear();
  for (const auto& t : mesh) out.push_back(cast<T>(pose.apply(t)));
}

// `conservative` (double only): every triangle test widened by the pair's error bound
// (collide/error_bound.hpp), so that no pair the exact oracle sees is missed. `world`: both
// meshes moved into world coordinates in double, as the oracle does, then rounded to T.
template <class T>
class AllTriangles final : public HostNarrowPhase {
 public:
  AllTriangles(TriTest test, bool conservative, Frame frame, int threads)
      : test_(test), conservative_(conservative), world_(frame == Frame::World), threads_(threads) {}

  void prepare(const SceneGeometry& geometry) override {
    geometry_ = &geometry;
    meshes_ = LeafMeshes<T>(geometry.meshes);
    radius_ = mesh_radii(geometry.meshes);
    threads_state_.assign(std::size_t(threads_), {});
  }

  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    parallel::decide_pairs(candidates, threads_state_, hits_, out, [&](ThreadState& state, const Pair& pair) {
      return world_ ? decide_in_world(poses, pair, state) : decide(poses, pair, state);
    });
  }

  NarrowCounters counters() const override { return parallel::summed_counters(threads_state_); }

 private:
  /// A thread's own: the world frame's moved meshes and its share of the counters.
  struct alignas(64) ThreadState {
    std::vector<Triangle<T>> a_world, b_world;
    NarrowCounters counters;
  };

  bool decide(std::span<const Pose> poses, const Pair& pair, ThreadState& state) const {
    const Pose& pa = poses[pair.i];
    const Pose& pb = poses[pair.j];
    const Affine<T> b_in_a = cast<T>(relative_affine(pa, pb));
    const uint32_t ma = geometry_->object_mesh[pair.i], mb = geometry_->object_mesh[pair.j];
    const auto& a = meshes_.triangles[ma];
    const auto& b = meshes_.triangles[mb];
    const T slack = conservative_ ? T(conservative_slack(pa.affine, pa.similarity ? pa.scale : 0.0, pb.affine,
                                                         radius_[ma], radius_[mb]))
                                  : T(0);
    uint64_t tests = 0;
    const bool contact = !a.empty() && first_contact_in_box(meshes_.boxes[ma], meshes_.triangle_boxes[ma].data(),
                                                            a.data(), uint32_t(a.size()), b.data(), uint32_t(b.size()),
                                                            b_in_a, test_, tests, slack);
    state.counters.add_pair(0, tests);
    return contact;
  }

  bool decide_in_world(std::span<const Pose> poses, const Pair& pair, ThreadState& state) const {
    moved(poses[pair.i].affine, geometry_->mesh_of(pair.i), state.a_world);
    moved(poses[pair.j].affine, geometry_->mesh_of(pair.j), state.b_world);
    uint64_t tests = 0;
    bool contact = false;
    for (std::size_t j = 0; j < state.b_world.size() && !contact; ++j)
      for (std::size_t i = 0; i < state.a_world.size() && !contact; ++i) {
        ++tests;
        contact = triangles_intersect(test_, state.a_world[i], state.b_world[j]);
      }
    state.counters.add_pair(0, tests);
    return contact;
  }

  TriTest test_;
  bool conservative_, world_;
  int threads_;
  const SceneGeometry* geometry_ = nullptr;
  LeafMeshes<T> meshes_;
  std::vector<double> radius_;  // largest absolute coordinate of each mesh
  std::vector<ThreadState> threads_state_;
  std::vector<uint8_t> hits_;
};

// The oracle: both meshes moved into world coordinates in double (pose by pose, as the scene
// defines them), then every triangle pair decided with exact predicates. `filtered` first asks
// the conservative test in float, then in double (in a's frame, each widened by its own error
// bound): where one proves the triangles apart, they are; only the pairs neither can decide go to
// the exact predicates, so the answers are the oracle's.
class ExactAllTriangles final : public HostNarrowPhase {
 public:
  ExactAllTriangles(bool filtered, int threads) : filtered_(filtered), threads_(threads) {}

  void prepare(const SceneGeometry& geometry) override {
    geometry_ = &geometry;
    radius_ = mesh_radii(geometry.meshes);
    meshes_f_.clear();
    for (const Mesh& mesh : geometry.meshes) {
      std::vector<Triangle<float>>& converted = meshes_f_.emplace_back();
      for (const auto& t : mesh) converted.push_back(cast<float>(t));
    }
    threads_state_.assign(std::size_t(threads_), {});
  }

  void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) override {
    parallel::decide_pairs(candidates, threads_state_, hits_, out,
                           [&](ThreadState& state, const Pair& pair) { return decide(poses, pair, state); });
  }

  NarrowCounters counters() const override { return parallel::summed_counters(threads_state_); }

 private:
  /// A thread's own: the pair's moved meshes and its share of the counters.
  struct alignas(64) ThreadState {
    std::vector<Triangle<double>> a_world, b_world, b_in_a;
    std::vector<Triangle<float>> b_in_a_f;
    NarrowCounters counters;
  };

  bool decide(std::span<const Pose> poses, const Pair& pair, ThreadState& state) const {
    const Pose& pa = poses[pair.i];
    const Pose& pb = poses[pair.j];
    const uint32_t ma = geometry_->object_mesh[pair.i], mb = geometry_->object_mesh[pair.j];
    const Mesh& a = geometry_->meshes[ma];
    const Mesh& b = geometry_->meshes[mb];
    NarrowCounters& counters = state.counters;
    bool in_world = false;  // the world coordinates are made on the first escalation only
    double slack = 0, slack_f = 0;
    if (filtered_) {
      const Affine<double> rel = relative_affine(pa, pb);
      moved(rel, b, state.b_in_a);
      const Affine<float> rel_f = cast<float>(rel);
      state.b_in_a_f.clear();
      for (const auto& t : meshes_f_[mb]) state.b_in_a_f.push_back(rel_f.apply(t));
      const PairErrorBound e = pair_error_bound(pa.affine, pa.similarity ? pa.scale : 0.0, pb.affine, radius_[ma],
                                                radius_[mb]);
      slack = conservative_slack(e);
      slack_f = conservative_slack_float(e);
    }
    const std::vector<Triangle<float>>& a_f = meshes_f_[ma];
    uint64_t tests = 0;
    bool contact = false;
    for (std::size_t j = 0; j < b.size() && !contact; ++j)
      for (std::size_t i = 0; i < a.size() && !contact; ++i) {
        ++tests;
        if (filtered_) {
          if (!triangle_contact(a_f[i], state.b_in_a_f[j], TriTest::Sat, float(slack_f)))
            continue;  // proven apart in float
          ++counters.refined_tests;
          if (!triangle_contact(a[i], state.b_in_a[j], TriTest::Sat, slack)) continue;  // proven apart in double
        }
        ++counters.escalated_tests;
        if (!in_world) {
          moved(pa.affine, a, state.a_world);
          moved(pb.affine, b, state.b_world);
          in_world = true;
        }
        contact = exact_triangles_intersect(state.a_world[i], state.b_world[j]);
      }
    counters.add_pair(0, tests);
    return contact;
  }

  bool filtered_;
  int threads_;
  const SceneGeometry* geometry_ = nullptr;
  std::vector<double> radius_;
  std::vector<std::vector<Triangle<float>>> meshes_f_;  // the float stage's copies of the meshes
  std::vector<ThreadState> threads_state_;
  std::vector<uint8_t> hits_;
};

}  // namespace

std::unique_ptr<NarrowPhase> make_all_triangles(const StrategyOptions& options, const OptionValues& values) {
  if (options.frame == Frame::World && options.precision != Precision::Float && options.precision != Precision::Double)
    throw UnsupportedError("the world frame is for float and double; " + std::string(to_string(options.precision)) +
                           " has its own (exact: world coordinates in double; conservative: its bound is the object "
                           "frame's)");
  const int threads = threads_of(values);
  if (options.precision == Precision::Exact || options.precision == Precision::Filtered)
    return std::make_unique<ExactAllTriangles>(options.precision == Precision::Filtered, threads);
  if (options.precision == Precision::Conservative)
    return std::make_unique<AllTriangles<double>>(options.triangle_test, true, Frame::Object, threads);
  if (options.precision == Precision::Float)
    return std::make_unique<AllTriangles<float>>(options.triangle_test, false, options.frame, threads);
  return std::make_unique<AllTriangles<double>>(options.triangle_test, false, options.frame, threads);
}

}  // namespace collide
