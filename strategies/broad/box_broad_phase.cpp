// The CPU box broad phases' shared frame: each object's box (kept where its pose did not change),
// then the strategy's pairs from the boxes.
#include "strategies/broad_phase.hpp"
#include "strategies/parallel.hpp"

namespace collide {

void BoxBroadPhase::find_host(std::span<const Pose> poses, std::vector<Pair>& out) {
  const std::size_t n = poses.size();
  const int t = parallel::threads_for(n, threads_);
  kept_boxes_ = keep_unmoved_ ? unmoved_.update(poses, unmoved_marks_, t) : 0;
  const bool keep = kept_boxes_ && boxes_.size() == n;
  if (!keep) {
    kept_boxes_ = 0;
    boxes_.resize(n);
  }
  // Each box is its pose's and mesh's alone: any split of the objects gives the same boxes.
  parallel::for_parts(n, std::size_t(t), t, false, [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      if (!keep || !unmoved_marks_[i]) boxes_[i] = builder_->box_of(i, poses[i]);
  });
  out.clear();
  pairs_from_boxes(boxes_, out);
}

}  // namespace collide
