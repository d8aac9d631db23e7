#pragma once
// The narrow-phase interface: from a frame's candidates (the broad phase's hand-off) to the pairs
// whose surfaces touch.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "collide/scene.hpp"
#include "strategies/broad_phase.hpp"

namespace collide {

/// Work done since prepare(), for throughput and load-balance figures.
struct NarrowCounters {
  uint64_t box_tests = 0;
  uint64_t triangle_tests = 0;
  uint64_t pairs_tested = 0;     ///< candidates the narrow phase decided
  uint64_t max_pair_tests = 0;   ///< the most box plus triangle tests one pair took
  uint64_t escalated_tests = 0;  ///< triangle tests a cheaper precision could not decide (exact, filtered)
  uint64_t refined_tests = 0;    ///< filtered: triangle tests its float stage passed on to its double stage
  /// --static where the candidates stay on the device: candidates of two unmoved objects that
  /// kept the last frame's answer (not in pairs_tested)
  uint64_t kept_pairs = 0;
  /// The load imbalance the earlier CUDA port measured: the slowest pair's work over the mean pair's.
  double imbalance() const {
    return pairs_tested && (box_tests + triangle_tests)
               ? double(max_pair_tests) * double(pairs_tested) / double(box_tests + triangle_tests)
               : 0.0;
  }
  /// Another share of the same work (a thread's): the sums added, the most kept.
  void add(const NarrowCounters& o) {
    box_tests += o.box_tests;
    triangle_tests += o.triangle_tests;
    pairs_tested += o.pairs_tested;
    max_pair_tests = o.max_pair_tests > max_pair_tests ? o.max_pair_tests : max_pair_tests;
    escalated_tests += o.escalated_tests;
    refined_tests += o.refined_tests;
  }
  void add_pair(uint64_t boxes, uint64_t triangles) {
    box_tests += boxes;
    triangle_tests += triangles;
    ++pairs_tested;
    if (boxes + triangles > max_pair_tests) max_pair_tests = boxes + triangles;
  }
};

class NarrowPhase {
 public:
  virtual ~NarrowPhase() = default;
  /// Builds per-mesh data (trees, converted triangles) once; objects instancing a mesh share it.
  virtual void prepare(const SceneGeometry& geometry) = 0;
  /// Replaces `out` with the candidates whose closed surfaces intersect in this frame, in any
  /// order (sorted where the registry entry says so). Each pair stops at its first triangle
  /// contact. The candidates come as the registry entry says the strategy takes them (Host always).
  virtual void collide(const Candidates& candidates, std::vector<Pair>& out) = 0;
  virtual NarrowCounters counters() const = 0;
  /// The last frame's device profile, where the strategy runs on a device.
  virtual std::optional<DeviceProfile> last_profile() const { return std::nullopt; }

  /// collide() on host candidates and host poses (derived classes bring it in with `using`).
  void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) {
    Candidates c;
    c.host_pairs = candidates;
    c.host_poses = poses;
    collide(c, out);
  }
};

/// A narrow phase that takes host candidates and host poses (every CPU strategy, the peers).
class HostNarrowPhase : public NarrowPhase {
 public:
  using NarrowPhase::collide;
  void collide(const Candidates& candidates, std::vector<Pair>& out) final;

 protected:
  virtual void collide_host(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) = 0;
};

}  // namespace collide
