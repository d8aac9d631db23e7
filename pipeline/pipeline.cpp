#include "pipeline.hpp"

#include <algorithm>
#include <cassert>
#include <iterator>

#include "collide/error.hpp"
#include "collide/timing.hpp"

namespace collide {

Pipeline::Pipeline(const SceneGeometry& geometry, const PipelineConfig& config)
    : config_(config), narrow_info_(&find_narrow(config.narrow)) {
  if (config.options.frame == Frame::World && !narrow_info_->world_frame)
    throw UnsupportedError("narrow phase '" + config.narrow +
                           "' computes in the first object's frame only; --frame world is all-triangles' and gpu-all-triangles'");
  broad_ = find_broad(config.broad).make(config.options);
  narrow_ = narrow_info_->make(config.options);
  broad_->prepare(geometry);
  narrow_->prepare(geometry);
}

namespace {

void check_frame_poses(const NarrowStrategy& narrow, std::span<const Pose> poses, std::size_t frame,
                       const std::string& source) {
  if (narrow.handles_general_affine) return;
  for (std::size_t i = 0; i < poses.size(); ++i)
    if (!poses[i].similarity)
      throw UnsupportedError(source + ": frame " + std::to_string(frame) + " object " + std::to_string(i) +
                             ": pose has non-uniform scale or shear, which narrow phase '" + narrow.name +
                             "' cannot handle (use --narrow all-triangles)");
}

}  // namespace

void Pipeline::check_poses(std::span<const Pose> poses, std::size_t frame, const std::string& source) const {
  check_frame_poses(*narrow_info_, poses, frame, source);
}

void check_replay_poses(const Replay& replay, const std::string& narrow, const std::string& source) {
  const NarrowStrategy& strategy = find_narrow(narrow);
  for (std::size_t f = 0; f < replay.frame_count(); ++f) check_frame_poses(strategy, replay.frame(f), f, source);
}

Disagreement disagreement(const std::vector<std::vector<Pair>>& truth, const std::vector<std::vector<Pair>>& got) {
  Disagreement d;
  std::vector<Pair> differing;
  for (std::size_t f = 0; f < truth.size() && f < got.size(); ++f) {
    differing.clear();
    std::set_difference(truth[f].begin(), truth[f].end(), got[f].begin(), got[f].end(), std::back_inserter(differing));
    d.missed += differing.size();
    differing.clear();
    std::set_difference(got[f].begin(), got[f].end(), truth[f].begin(), truth[f].end(), std::back_inserter(differing));
    d.extra += differing.size();
  }
  return d;
}

std::vector<Pair> Pipeline::detect(std::span<const Pose> poses, FrameStats* stats) {
  return detect_frame(poses, nullptr, stats);
}

bool Pipeline::takes_resident_poses() const {
  return config_.options.chain_phases && broad_->takes_resident_poses() && broad_->queues_pairs_on_device() &&
         narrow_->takes_device_pairs() && narrow_->takes_pending_pairs();
}

void Pipeline::require_resident_poses() const {
  if (!takes_resident_poses())
    throw UnsupportedError("poses on the device (--motion device) need a GPU broad phase and a GPU narrow phase that "
                           "chain (--chain on; every gpu- narrow phase but gpu-bfs, in float or double), not '" +
                           config_.broad + "' and '" + config_.narrow + "'");
}

std::vector<Pair> Pipeline::detect_resident(const ResidentPoses& poses, FrameStats* stats) {
  require_resident_poses();
  return detect_frame({}, &poses, stats);
}

std::vector<Pair> Pipeline::detect_frame(std::span<const Pose> poses, const ResidentPoses* resident, FrameStats* stats) {
  // Two GPU phases hand the candidates over on the device: only the colliding pairs come back.
  const bool on_device = broad_->keeps_pairs_on_device() && narrow_->takes_device_pairs();
  // Chained, the narrow phase's work queues behind the broad phase's and the frame waits once.
  const bool chained = on_device && config_.options.chain_phases && broad_->queues_pairs_on_device() &&
                       narrow_->takes_pending_pairs();
  auto start = std::chrono::steady_clock::now();
  DeviceCandidates device_candidates;
  if (resident)
    device_candidates = broad_->queue_resident_pairs(*resident);
  else if (chained)
    device_candidates = broad_->queue_device_pairs(poses);
  else if (on_device)
    device_candidates = broad_->find_device_pairs(poses);
  else
    broad_->find_pairs(poses, candidates_);
  device_candidates.host_poses = poses;
  double broad_seconds = seconds_since(start);
  start = std::chrono::steady_clock::now();
  std::vector<Pair> colliding;
  double settle_seconds = 0;  // the broad phase's, inside the narrow phase's stretch
  if (on_device)
    narrow_->collide_device(device_candidates, colliding);
  else
    narrow_->collide(poses, candidates_, colliding);
  if (chained) {
    // The broad phase's count is on the host now; where its pairs did not all fit, the narrow
    // phase saw only those that did, and decides the frame again (the overflow's cost).
    const auto settle_start = std::chrono::steady_clock::now();
    bool emitted_again = false;
    device_candidates = broad_->finish_queued_pairs(emitted_again);
    device_candidates.host_poses = poses;
    settle_seconds = seconds_since(settle_start);
    broad_seconds += settle_seconds;
    if (emitted_again) {
      colliding.clear();
      narrow_->collide_device(device_candidates, colliding);
    }
  }
  // GPU narrow phases return their pairs sorted already (on the device), which their tests hold
  // them to; the others' are checked (O(N)) and sorted where they are not.
  const auto result_start = std::chrono::steady_clock::now();
  if (narrow_->sorts_its_pairs()) assert(std::is_sorted(colliding.begin(), colliding.end()));
  else if (!std::is_sorted(colliding.begin(), colliding.end())) std::sort(colliding.begin(), colliding.end());
  const double result_seconds = seconds_since(result_start);
  last_stats_ = {on_device ? device_candidates.count : candidates_.size(), broad_seconds,
                 seconds_since(start) - settle_seconds, std::nullopt, std::nullopt, on_device, chained};
  last_stats_.result_seconds = result_seconds;
  if (stats) *stats = last_frame_stats();
  return colliding;
}

FrameStats Pipeline::last_frame_stats() const {
  FrameStats stats = last_stats_;
  stats.broad_profile = broad_->last_profile();
  stats.narrow_profile = narrow_->last_profile();
  return stats;
}

RunResult run_replay(const Replay& replay, const PipelineConfig& config, const std::string& source,
                 const std::function<void(std::size_t)>& on_frame) {
  Pipeline pipeline(replay.geometry, config);
  check_replay_poses(replay, config.narrow, source);
  RunResult result;
  result.frames.reserve(replay.frame_count());
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    FrameStats stats;
    result.frames.push_back(pipeline.detect(replay.frame(f), &stats));
    result.stats.push_back(stats);
    if (on_frame) on_frame(f);
  }
  result.counters = pipeline.counters();
  return result;
}

}  // namespace collide
