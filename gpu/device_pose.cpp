#include "device_pose.hpp"

#include <boost/asio/post.hpp>
#include <boost/asio/thread_pool.hpp>
#include <cstdint>

namespace collide::gpu {

struct HostThread::Pool {
  boost::asio::thread_pool pool{1};
};

HostThread::HostThread() : pool_(std::make_unique<Pool>()) {}

HostThread::~HostThread() { pool_->pool.join(); }

std::future<void> HostThread::run(std::function<void()> job) {
  std::packaged_task<void()> task(std::move(job));
  std::future<void> done = task.get_future();
  boost::asio::post(pool_->pool, std::move(task));
  return done;
}

void stage_poses(std::span<const Pose> poses, DevicePose* out) {
  const auto n = static_cast<std::int64_t>(poses.size());
  // The earlier CUDA port's largest frame already repays waking the team
  // (docs/decisions/pose-staging.md).
#pragma omp parallel for schedule(static) if (n >= 2048)
  for (std::int64_t i = 0; i < n; ++i) {
    const Pose& p = poses[std::size_t(i)];
    out[i] = {p.affine, p.stretch, p.similarity ? p.scale : 0.0};
  }
}

}  // namespace collide::gpu
