#include "collide/unmoved.hpp"

namespace collide {

std::size_t UnmovedObjects::update(std::span<const Pose> poses, std::vector<uint8_t>& unmoved, int threads) {
  unmoved.assign(poses.size(), 0);
  if (last_.size() != poses.size()) {
    last_.assign(poses.begin(), poses.end());
    return 0;
  }
  const long long n = (long long)poses.size();
  // A thread is worth its start from a few thousand poses (a comparison and a copy each).
  const int t = n >= 8192 ? (threads > 1 ? threads : 1) : 1;
  std::size_t count = 0;
#pragma omp parallel for num_threads(t) schedule(static) reduction(+ : count) if (t > 1)
  for (long long i = 0; i < n; ++i)
    if (same_pose_bits(last_[std::size_t(i)], poses[std::size_t(i)])) {
      unmoved[std::size_t(i)] = 1;
      ++count;
    } else {
      last_[std::size_t(i)] = poses[std::size_t(i)];
    }
  return count;
}

}  // namespace collide
