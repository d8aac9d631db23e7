#pragma once
// Objects that did not move (--static): a pose bit-identical to the previous frame's gives every
// deterministic computation on it (a box, a pair's answer) the previous frame's result.
#include <cstdint>
#include <cstring>
#include <span>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

/// Whether two poses hold the same bits: the affine map, the similarity flag and the derived scale
/// and stretch. Bits, not ==: 0 and -0 differ, and so do poses within rounding of each other.
inline bool same_pose_bits(const Pose& a, const Pose& b) {
  static_assert(sizeof(Affine<double>) == 12 * sizeof(double), "the affine map holds no padding to compare");
  return std::memcmp(&a.affine, &b.affine, sizeof a.affine) == 0 && a.similarity == b.similarity &&
         std::memcmp(&a.scale, &b.scale, sizeof a.scale) == 0 &&
         std::memcmp(&a.stretch, &b.stretch, sizeof a.stretch) == 0;
}

/// The previous frame's poses, to tell which objects kept theirs.
class UnmovedObjects {
 public:
  /// Forgets the previous frame: the next frame's objects all count as moved.
  void restart() { last_.clear(); }
  /// Sets `unmoved[i]` to 1 where object i's pose is bit-identical to the previous call's (else 0),
  /// and keeps these poses for the next call; returns how many are. The first frame, or one with
  /// another object count, has none.
  /// `threads`: the comparison spread over up to that many (the same marks for any count).
  std::size_t update(std::span<const Pose> poses, std::vector<uint8_t>& unmoved, int threads = 1);

 private:
  std::vector<Pose> last_;
};

}  // namespace collide
