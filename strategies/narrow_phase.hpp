#pragma once
// The narrow-phase interface: from candidate pairs to the pairs whose surfaces touch.
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "broad_phase.hpp"
#include "collide/scene.hpp"

namespace collide {

/// Work done since prepare(), for throughput and load-balance figures.
struct NarrowCounters {
  uint64_t box_tests = 0;
  uint64_t triangle_tests = 0;
  uint64_t pairs_tested = 0;    ///< candidates the narrow phase decided
  uint64_t max_pair_tests = 0;  ///< the most box plus triangle tests one pair took
  uint64_t escalated_tests = 0; ///< triangle tests a cheaper precision could not decide (exact, filtered)
  uint64_t refined_tests = 0;   ///< filtered: triangle tests its float stage passed on to its double stage
  /// The earlier CUDA port's load imbalance: the slowest pair's work over the mean pair's.
  double imbalance() const {
    return pairs_tested && (box_tests + triangle_tests)
               ? double(max_pair_tests) * double(pairs_tested) / double(box_tests + triangle_tests)
               : 0.0;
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
  /// order. Each pair stops at its first triangle contact.
  virtual void collide(std::span<const Pose> poses, std::span<const Pair> candidates, std::vector<Pair>& out) = 0;
  /// Whether collide_device works (GPU strategies): candidates a GPU broad phase left on the device.
  virtual bool takes_device_pairs() const { return false; }
  virtual void collide_device(const DeviceCandidates& candidates, std::vector<Pair>& out);
  /// Whether collide_device also takes pending candidates (a queued broad frame's): it queues its
  /// work behind their event and reads their count on the device.
  virtual bool takes_pending_pairs() const { return false; }
  /// Whether collide and collide_device leave `out` sorted, so that the pipeline need not check
  /// (146,000 pairs take it 0.1 to 0.2 ms on the development machine's CPU).
  virtual bool sorts_its_pairs() const { return false; }
  virtual NarrowCounters counters() const = 0;
  /// The last frame's device profile, where the strategy runs on a device.
  virtual std::optional<DeviceProfile> last_profile() const { return std::nullopt; }
};

}  // namespace collide
