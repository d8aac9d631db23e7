#include "pipeline.hpp"

#include <algorithm>
#include <cassert>
#include <iterator>

#include "collide/error.hpp"
#include "collide/stage.hpp"
#include "collide/timing.hpp"
#include "gpu/device_pose.hpp"
#include "strategies/parallel.hpp"
#if COLLIDE_HAVE_CUDA
#include <cuda_runtime_api.h>
#endif

namespace collide {

namespace {

Handoff handoff_between(const BroadStrategy& broad, const NarrowStrategy& narrow, const StrategyOptions& options) {
  if (!broad.offers.device || !narrow.takes.device) return Handoff::Host;
  const auto& refined = narrow.refines_on_host;
  const bool refines = std::find(refined.begin(), refined.end(), options.precision) != refined.end();
  return options.chain_phases && broad.offers.queued && narrow.takes.queued && !refines ? Handoff::Queued
                                                                                        : Handoff::Device;
}

}  // namespace

Pipeline::Pipeline(const SceneGeometry& geometry, const PipelineConfig& config)
    : config_(config), broad_info_(&find_broad(config.broad)), narrow_info_(&find_narrow(config.narrow)) {
  check_options_known(config.options.values, *broad_info_, narrow_info_);
  if (config.options.frame == Frame::World && !narrow_info_->world_frame)
    throw UnsupportedError(
        "narrow phase '" + config.narrow +
        "' computes in the first object's frame only; --frame world is all-triangles' and gpu-all-triangles'");
  handoff_ = handoff_between(*broad_info_, *narrow_info_, config.options);
  threads_ = pair_threads(*broad_info_, narrow_info_, config.options.values);
  static_pairs_.set_threads(threads_);
  set_stage("building the scene (%zu objects, %zu meshes: %s and %s)", geometry.object_count(), geometry.meshes.size(),
            config.broad.c_str(), config.narrow.c_str());
  broad_ = broad_info_->make(config.options);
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

namespace {

uint64_t pair_key(const Pair& p) { return uint64_t(p.i) << 32 | p.j; }

}  // namespace

std::size_t StaticPairCache::split(std::span<const Pose> poses, std::span<const Pair> candidates,
                                   std::vector<Pair>& to_test, std::vector<Pair>& kept_colliding) {
  to_test.clear();
  kept_colliding.clear();
  // A pair needs two unmoved objects, and an answer from last frame.
  if (unmoved_.update(poses, marks_, threads_) < 2 || candidates_.empty()) return 0;
  // Each candidate's lookups on the threads (each its own), then the split in candidate order.
  const std::size_t n = candidates.size();
  const int t = parallel::threads_for(n, threads_);
  answers_.resize(n);
  parallel::for_parts(n, std::size_t(t), t, false, [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) {
      const Pair& p = candidates[k];
      const bool kept = marks_[p.i] && marks_[p.j] &&
                        std::binary_search(candidates_.begin(), candidates_.end(), pair_key(p));
      answers_[k] = !kept ? kTest : std::binary_search(colliding_.begin(), colliding_.end(), p) ? kColliding : kApart;
    }
  });
  std::size_t answered = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (answers_[k] == kTest) {
      to_test.push_back(candidates[k]);
      continue;
    }
    ++answered;
    if (answers_[k] == kColliding) kept_colliding.push_back(candidates[k]);
  }
  return answered;
}

void StaticPairCache::record(std::span<const Pair> candidates, std::span<const Pair> colliding) {
  candidates_.resize(candidates.size());
  std::transform(candidates.begin(), candidates.end(), candidates_.begin(), pair_key);
  if (!std::is_sorted(candidates_.begin(), candidates_.end())) parallel::sort(candidates_, scratch_, threads_);
  colliding_.assign(colliding.begin(), colliding.end());
}

std::vector<Pair> Pipeline::detect(std::span<const Pose> poses, FrameStats* stats, std::span<const Pose> next) {
  return detect_frame({poses, nullptr, next}, stats);
}

std::vector<Pair> Pipeline::detect(const FramePoses& frame, FrameStats* stats) {
  if (frame.resident) throw UnsupportedError("Pipeline::detect takes host poses; resident ones go to detect_resident");
  return detect_frame(frame, stats);
}

bool Pipeline::takes_resident_poses() const { return handoff_ == Handoff::Queued && broad_info_->offers.resident; }

void Pipeline::require_resident_poses() const {
  if (!takes_resident_poses())
    throw UnsupportedError(
        "poses on the device (--motion device) need a broad phase that takes them there, chained "
        "(--chain on) to a narrow phase that takes queued candidates (GPU phases; every GPU "
        "narrow phase but gpu-bfs), not '" +
        config_.broad + "' and '" + config_.narrow + "'");
}

std::vector<Pair> Pipeline::detect_resident(const ResidentPoses& poses, FrameStats* stats) {
  require_resident_poses();
  return detect_frame({{}, &poses}, stats);
}

std::vector<Pair> Pipeline::detect_frame(const FramePoses& frame, FrameStats* stats) {
  const std::span<const Pose> poses = frame.host;
  const ResidentPoses* resident = frame.resident;
  // One path for every pair of phases: the broad phase hands its candidates over as this pipeline's
  // hand-off says (host, device, or queued behind its work so that the frame waits once).
  auto start = std::chrono::steady_clock::now();
  Candidates candidates = broad_->find(frame, handoff_);
  double broad_seconds = seconds_since(start);
  start = std::chrono::steady_clock::now();
  // --static, where the candidates are on the host: those of two unmoved objects keep last frame's
  // answer, and only the others go to the narrow phase. Candidates left on the device all go there.
  const bool keep_static = config_.options.keep_unmoved && handoff_ == Handoff::Host && !resident;
  std::size_t static_pairs = 0;
  Candidates tested = candidates;
  if (keep_static) {
    static_pairs = static_pairs_.split(poses, candidates.host_pairs, to_test_, kept_colliding_);
    if (static_pairs) tested.host_pairs = to_test_;
  }
  // Where the candidates stay on the device, a GPU narrow phase keeps the unmoved pairs' answers
  // itself (its counters say how many).
  const bool kept_on_device = config_.options.keep_unmoved && handoff_ != Handoff::Host;
  const uint64_t kept_before = kept_on_device ? narrow_->counters().kept_pairs : 0;
  std::vector<Pair> colliding;
  try {
    narrow_->collide(tested, colliding);
  } catch (...) {
    if (keep_static) static_pairs_.forget();
    throw;
  }
  double settle_seconds = 0;  // the broad phase's, inside the narrow phase's stretch
  if (handoff_ == Handoff::Queued) {
    // The broad phase's count is on the host now; where its pairs did not all fit, the narrow
    // phase saw only those that did, and decides the frame again (the overflow's cost).
    const auto settle_start = std::chrono::steady_clock::now();
    bool emitted_again = false;
    candidates = broad_->settle(emitted_again);
    settle_seconds = seconds_since(settle_start);
    broad_seconds += settle_seconds;
    if (emitted_again) {
      candidates.repeats_frame = true;
      colliding.clear();
      narrow_->collide(candidates, colliding);
    }
  }
  // Narrow phases whose registry entry says so return their pairs sorted (GPU ones, on the
  // device), which their tests hold them to; the others' are checked (O(N)) and sorted where not.
  const auto result_start = std::chrono::steady_clock::now();
  if (narrow_info_->sorts_its_pairs) assert(std::is_sorted(colliding.begin(), colliding.end()));
  else if (!std::is_sorted(colliding.begin(), colliding.end())) parallel::sort(colliding, sort_scratch_, threads_);
  if (!kept_colliding_.empty()) {  // disjoint from the narrow phase's: each candidate went one way
    std::sort(kept_colliding_.begin(), kept_colliding_.end());
    const auto tested_end = colliding.insert(colliding.end(), kept_colliding_.begin(), kept_colliding_.end());
    std::inplace_merge(colliding.begin(), tested_end, colliding.end());
    kept_colliding_.clear();
  }
  if (keep_static) static_pairs_.record(candidates.host_pairs, colliding);
  const double result_seconds = seconds_since(result_start);
  last_stats_ = {candidates.size(),
                 broad_seconds,
                 seconds_since(start) - settle_seconds,
                 std::nullopt,
                 std::nullopt,
                 handoff_ != Handoff::Host,
                 handoff_ == Handoff::Queued};
  last_stats_.result_seconds = result_seconds;
  last_stats_.static_pairs = kept_on_device ? std::size_t(narrow_->counters().kept_pairs - kept_before) : static_pairs;
  if (stats) *stats = last_frame_stats();
  return colliding;
}

FrameStats Pipeline::last_frame_stats() const {
  FrameStats stats = last_stats_;
  stats.broad_profile = broad_->last_profile();
  stats.narrow_profile = narrow_->last_profile();
  return stats;
}

PinnedPoses::PinnedPoses(std::span<const Pose> poses, bool wanted, PoseUpload form) : poses_(poses), form_(form) {
#if COLLIDE_HAVE_CUDA
  if (!wanted || poses.empty()) return;
  if (form == PoseUpload::Affine) {
    // Registering reads nothing and writes nothing: the poses stay the caller's, unchanged.
    void* data = const_cast<Pose*>(poses.data());
    if (cudaHostRegister(data, poses.size_bytes(), cudaHostRegisterDefault) == cudaSuccess) pinned_ = data;
    else (void)cudaGetLastError();  // too much to lock, or locked already: staged instead
    return;
  }
  // Every frame in the rigid form once, as the staging would make it frame by frame.
  const bool doubles = form == PoseUpload::Rigid;
  if (cudaMallocHost(&rigid_, poses.size() * gpu::rigid_pose_bytes(form)) != cudaSuccess) {
    (void)cudaGetLastError();  // too much to lock: staged instead
    rigid_ = nullptr;
    return;
  }
  const bool rigid = doubles ? gpu::stage_rigid_poses(poses, static_cast<gpu::RigidPose<double>*>(rigid_))
                             : gpu::stage_rigid_poses(poses, static_cast<gpu::RigidPose<float>*>(rigid_));
  if (!rigid) {  // a pose no rigid form carries: every frame staged, and sent affine where it must
    cudaFreeHost(rigid_);
    rigid_ = nullptr;
  }
#else
  (void)wanted;
#endif
}

PinnedPoses::~PinnedPoses() {
#if COLLIDE_HAVE_CUDA
  // An upload ahead may still read them (the last frame's next): every copy first.
  if (pinned_ || rigid_) cudaDeviceSynchronize();
  if (pinned_) cudaHostUnregister(pinned_);
  if (rigid_) cudaFreeHost(rigid_);
#endif
}

const void* PinnedPoses::rigid_of(std::span<const Pose> frame) const {
  if (!rigid_ || frame.empty() || frame.data() < poses_.data() ||
      frame.data() + frame.size() > poses_.data() + poses_.size())
    return nullptr;
  const std::size_t first = std::size_t(frame.data() - poses_.data());
  return static_cast<const unsigned char*>(rigid_) + first * gpu::rigid_pose_bytes(form_);
}

FramePoses PinnedPoses::frame(std::span<const Pose> poses, std::span<const Pose> next) const {
  FramePoses f{poses, nullptr, next};
  f.rigid = rigid_of(poses);
  f.next_rigid = rigid_of(next);
  if (f.rigid || f.next_rigid) f.rigid_form = form_;
  return f;
}

RunResult run_replay(const Replay& replay, const PipelineConfig& config, const std::string& source,
                     const std::function<void(std::size_t)>& on_frame) {
  Pipeline pipeline(replay.geometry, config);
  const PinnedPoses pinned(replay.poses, pipeline.uploads_ahead(), config.options.pose_upload);
  check_replay_poses(replay, config.narrow, source);
  RunResult result;
  result.frames.reserve(replay.frame_count());
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    set_stage("detecting frame %zu of %zu (%s)", f, replay.frame_count(), source.c_str());
    FrameStats stats;
    const std::span<const Pose> next = f + 1 < replay.frame_count() ? replay.frame(f + 1) : std::span<const Pose>{};
    result.frames.push_back(pipeline.detect(pinned.frame(replay.frame(f), next), &stats));
    result.stats.push_back(stats);
    if (on_frame) on_frame(f);
  }
  result.counters = pipeline.counters();
  return result;
}

}  // namespace collide
