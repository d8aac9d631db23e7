// Registers every case of a suite with Google Benchmark and runs it. Each timed iteration is one
// frame; frames are replayed forth and back (0..F-1, F-2..0, 1..) so that consecutive frames stay
// coherent, as incremental strategies need. Before timing, one full pass over the frames warms
// up and records the pipeline's own answer (candidate and colliding pairs over all frames).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <regex>

#include "bench.hpp"
#include "collide/error.hpp"
#include "collide/stage.hpp"
#include "collide/timing.hpp"
#include "generators/extreme.hpp"
#include "pipeline/simulation.hpp"
#include "python_peers.hpp"
#include "strategies/auto_choice.hpp"
#if COLLIDE_HAVE_CUDA
#include "bench/references.hpp"
#include "pipeline/device_motion.hpp"
#endif

namespace collide::bench {
namespace {

// What tells a case's scene from another's: its part of the name (a suite's scenes have labels of
// their own).
std::string scene_key(const BenchCase& c) {
  if (!c.extreme.empty()) return c.extreme;
  if (c.labelled_scene()) return c.scene_part();
  return BenchCase{c.scene, {}}.name("");
}

// The frames a case replays: the scene's recorded motion, or where a response makes the motion
// depend on detection, a CPU simulation's (cell-sweep and obb-tree in double), which every case of
// the scene then replays.
Replay replay_of(const SceneDescription& scene) {
  if (scene.response == ResponseModel::None) return record_motion(scene);
  PipelineConfig simulated;
  simulated.broad = "cell-sweep";
  simulated.narrow = "obb-tree";
  return simulate(scene, simulated).replay;
}

// One scene alive at a time: cases of a scene are registered together, so each is made once.
class SceneCache {
 public:
  const Replay& get(const BenchCase& c) {
    if (!c.extreme.empty()) return find_extreme_scene(c.extreme).replay;
    if (c.replay_source) {  // a recorded run, replayed as it is
      recorded_ = c.replay_source();
      return *recorded_;
    }
    const std::string key = scene_key(c);
    if (key != key_) {
      replay_.reset();  // free the previous scene first: large scenes take gigabytes
      replay_ = std::make_unique<Replay>(replay_of(c.scene_source ? *c.scene_source() : make_brownian(c.scene)));
      key_ = key;
    }
    return *replay_;
  }

 private:
  std::string key_;
  std::unique_ptr<Replay> replay_;
  std::shared_ptr<const Replay> recorded_;
};

std::size_t pingpong(std::size_t step, std::size_t frames) {
  if (frames <= 1) return 0;
  const std::size_t period = 2 * (frames - 1), p = step % period;
  return p < frames ? p : period - p;
}

// Counters every benchmark carries: the scene's size, and the block size where a GPU strategy has one.
// Whether the case is what `--broad auto --narrow auto` runs on its scene on this machine: the
// rule's pair, every option its default but the precision. The report holds such a row to the best
// pair measured on its scene in the same run.
bool is_auto_pick(const BenchCase& c, SceneShape shape) {
  if (!c.python_peer.empty() || c.config.narrow.empty() || c.extreme.size()) return false;
  const StrategyChoice pick = choose_strategies(kAutoStrategy, kAutoStrategy, shape, device_available(Device::Gpu));
  BenchCase d = c;
  d.config.broad = pick.broad;
  d.config.narrow = pick.narrow;
  d.config.options = StrategyOptions{};
  d.config.options.precision = c.config.options.precision;
  return d.name("auto") == c.name("auto");
}

void scene_counters(benchmark::State& state, const SceneGeometry& geometry, std::size_t frames, const BenchCase& c,
                    const SceneShape& shape) {
  double triangles = 0;
  for (uint32_t m : geometry.object_mesh) triangles += double(geometry.meshes[m].size());
  state.counters["frames"] = double(frames);
  state.counters["objects"] = double(geometry.object_count());
  state.counters["triangles"] = triangles;
  state.counters["triangles_per_object"] = triangles / double(geometry.object_count());
  if (!c.python_peer.empty()) return;  // no strategy of the registry
  state.counters["auto_pick"] = is_auto_pick(c, shape) ? 1 : 0;
  if (find_broad(c.config.broad).device == Device::Gpu) state.counters["block_size"] = c.config.options.block_size;
  // The threads of the case's CPU phases (1 for the peers): every row with a CPU phase says it (not
  // `threads`, which is Google Benchmark's own key in a row: its threads running the benchmark).
  const BroadStrategy& broad = find_broad(c.config.broad);
  const NarrowStrategy* narrow = c.config.narrow.empty() ? nullptr : &find_narrow(c.config.narrow);
  if (broad.device == Device::Cpu || (narrow && narrow->device == Device::Cpu))
    state.counters["cpu_threads"] = pair_threads(broad, narrow, c.config.options.values);
}
void scene_counters(benchmark::State& state, const Replay& replay, const BenchCase& c) {
  scene_counters(state, replay.geometry, replay.frame_count(), c, shape_of(replay));
}

// The geometry a case's pipeline detects on: the scene's, or with a model (--model) a copy whose
// meshes are modelled. The oracle keeps the scene's (count_errors): a proxy's misses and extra
// contacts are counted against the meshes it stands for.
const SceneGeometry& case_geometry(const BenchCase& c, const SceneGeometry& scene, SceneGeometry& modelled) {
  if (!c.model.enabled) return scene;
  modelled = scene;
  model_shapes(modelled, c.model);
  return modelled;
}

// The replay's shape as the case's pipeline sees it: its shapes modelled, its poses the replay's.
SceneShape case_shape(const Replay& replay, const SceneGeometry& geometry) {
  SceneShape shape = shape_of(geometry);
  shape.general_affine = shape_of(replay).general_affine;
  return shape;
}

// Device profile of a GPU phase, summed over the timed frames.
struct ProfileSums {
  double transfer = 0, device = 0, operations = 0, submissions = 0, passes = 0, stage = 0, waits = 0, waited = 0,
         tail = 0;
  bool any = false;
  void add(const std::optional<DeviceProfile>& p) {
    if (!p) return;
    any = true;
    transfer += p->transfer_seconds;
    device += p->device_seconds;
    operations += double(p->device_operations);
    submissions += double(p->host_submissions);
    passes += double(p->sort_passes);
    stage += p->host_stage_seconds;
    waits += double(p->host_waits);
    waited += p->host_wait_seconds;
    tail += p->host_tail_seconds;
  }
};

// transfer_ms is on every row: both phases' transfers (0 where nothing crosses a bus). The broad
// phase's device counters keep their names (device_ms, ...); the narrow phase's carry "narrow_".
void write_profiles(benchmark::State& state, const ProfileSums& broad, const ProfileSums& narrow) {
  using benchmark::Counter;
  const auto per_frame = Counter::kAvgIterations;
  state.counters["transfer_ms"] = Counter(1e3 * (broad.transfer + narrow.transfer), per_frame);
  if (broad.any) {
    state.counters["device_ms"] = Counter(1e3 * broad.device, per_frame);
    state.counters["device_operations"] = Counter(broad.operations, per_frame);
    state.counters["host_submissions"] = Counter(broad.submissions, per_frame);
    state.counters["sort_passes"] = Counter(broad.passes, per_frame);
    state.counters["stage_ms"] = Counter(1e3 * broad.stage, per_frame);
    state.counters["host_waits"] = Counter(broad.waits, per_frame);
    state.counters["wait_ms"] = Counter(1e3 * broad.waited, per_frame);
  }
  if (narrow.any) {
    state.counters["narrow_device_ms"] = Counter(1e3 * narrow.device, per_frame);
    state.counters["narrow_transfer_ms"] = Counter(1e3 * narrow.transfer, per_frame);
    state.counters["narrow_device_operations"] = Counter(narrow.operations, per_frame);
    state.counters["narrow_stage_ms"] = Counter(1e3 * narrow.stage, per_frame);
    state.counters["narrow_host_waits"] = Counter(narrow.waits, per_frame);
    state.counters["narrow_wait_ms"] = Counter(1e3 * narrow.waited, per_frame);
    state.counters["narrow_tail_ms"] = Counter(1e3 * narrow.tail, per_frame);
  }
}

// The broad phase alone: candidates only, no narrow phase to hide its cost.
void run_broad_case(benchmark::State& state, const BenchCase& c, const Replay& replay) {
  StrategyOptions options = c.config.options;
  if (replay.frame_count() < 2) options.keep_unmoved = false;  // as run_case: each timed frame afresh
  auto broad = find_broad(c.config.broad).make(options);
  broad->prepare(replay.geometry);
  const PinnedPoses pinned(replay.poses, find_broad(c.config.broad).device == Device::Gpu && options.uploads_ahead(),
                           options.pose_upload);
  const std::size_t frames = replay.frame_count();
  double candidates_total = 0;
  const auto setup_start = std::chrono::steady_clock::now();
  std::size_t step = frames;  // as run_case: each frame told the next
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const Pose> next = replay.frame(f + 1 < frames ? f + 1 : pingpong(step, frames));
    candidates_total += double(broad->find(pinned.frame(replay.frame(f), next), Handoff::Host).host_pairs.size());
  }
  const double warmup_seconds = seconds_since(setup_start);
  double candidates = 0, seconds = 0;
  ProfileSums profile;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const std::span<const Pose> poses = replay.frame(pingpong(step, frames));
    ++step;
    const std::size_t pairs =
        broad->find(pinned.frame(poses, replay.frame(pingpong(step, frames))), Handoff::Host).host_pairs.size();
    const double t = seconds_since(start);
    state.SetIterationTime(t);
    seconds += t;
    candidates += double(pairs);
    profile.add(broad->last_profile());
  }
  using benchmark::Counter;
  const auto per_frame = Counter::kAvgIterations;
  scene_counters(state, replay, c);
  state.counters["candidate_pairs"] = Counter(candidates, per_frame);
  state.counters["broad_ms"] = Counter(1e3 * seconds, per_frame);
  write_profiles(state, profile, {});
  state.counters["candidate_pairs_all_frames"] = candidates_total;
  state.counters["warmup_s"] = warmup_seconds;
}

// The oracle's pairs of a scene, kept while cases of that scene follow one another (they are
// registered together): on large scenes the oracle costs more than the case it checks.
const std::vector<std::vector<Pair>>& oracle_pairs_of(const BenchCase& c, const Replay& replay) {
  static std::string key;
  static std::vector<std::vector<Pair>> frames;
  const std::string scene = scene_key(c);
  if (scene != key) {
    PipelineConfig oracle;
    // The extreme scenes (two objects, any pose) get the oracle itself. Larger scenes get the
    // same answers cheaper: cell-sweep gives brute force's candidates (tests/test_strategies.cpp)
    // without its N^2, and obb-tree's filtered mode the exact predicates' answers
    // (tests/test_accuracy.cpp) at a tree walk's cost, for the similarity poses they have.
    // So do big meshes, where every triangle pair of the reference is O(T^2) a pair. A recorded run
    // with a pose of non-uniform scale or shear keeps the reference's narrow phase, which takes it.
    std::size_t largest_mesh = 0;
    for (const Mesh& m : replay.geometry.meshes) largest_mesh = std::max(largest_mesh, m.size());
    const bool large = replay.geometry.object_count() > 64 || largest_mesh > 2048;
    const bool similar = std::all_of(replay.poses.begin(), replay.poses.end(),
                                     [](const Pose& p) { return p.similarity; });
    oracle.broad = large ? "cell-sweep" : kReferenceBroad;
    oracle.narrow = large && similar ? "obb-tree" : kReferenceNarrow;
    oracle.options.precision = large ? Precision::Filtered : Precision::Exact;
    frames = run_replay(replay, oracle).frames;
    key = scene;
  }
  return frames;
}

// The accuracy study: this case's pairs against the exact oracle's, frame by frame. The oracle
// decides the replay's meshes as they are (its narrow phases take no analytic shape): a declared
// shape's or a model's errors are what it differs from its triangles.
void count_errors(benchmark::State& state, const BenchCase& c, const Replay& replay,
                  const std::vector<std::vector<Pair>>& answer) {
  const std::vector<std::vector<Pair>>& truth = oracle_pairs_of(c, replay);
  const Disagreement d = disagreement(truth, answer);
  double oracle_pairs = 0;
  for (std::size_t f = 0; f < answer.size(); ++f) oracle_pairs += double(truth[f].size());
  state.counters["false_negatives"] = double(d.missed);
  state.counters["false_positives"] = double(d.extra);
  state.counters["oracle_pairs"] = oracle_pairs;
  // Where the scene's answer is known by construction, whether the oracle gives it (it must).
  if (c.extreme.empty()) return;
  if (const auto expected = find_extreme_scene(c.extreme).collide)
    state.counters["oracle_matches_construction"] = (oracle_pairs > 0) == *expected ? 1 : 0;
}

// What a pipeline case adds up over its timed frames.
struct FrameSums {
  double candidates = 0, colliding = 0, broad = 0, narrow = 0, motion = 0, result = 0, span = 0, static_pairs = 0;
  ProfileSums broad_profile, narrow_profile;
  bool on_device = false, chained = false;
  void add(const FrameStats& stats, std::size_t pairs) {
    candidates += double(stats.candidates);
    static_pairs += double(stats.static_pairs);
    colliding += double(pairs);
    broad += stats.broad_seconds;
    narrow += stats.narrow_seconds;
    motion += stats.motion_device_seconds;
    span += stats.frame_device_seconds;
    result += stats.result_seconds;
    broad_profile.add(stats.broad_profile);
    narrow_profile.add(stats.narrow_profile);
    on_device = stats.pairs_stayed_on_device;
    chained = stats.phases_chained;
  }
};

// The warm-up pass over a scene's frames: the pipeline's own answer, and what it took.
struct Warmup {
  double candidates = 0, colliding = 0, seconds = 0;
  std::vector<std::vector<Pair>> answer;
};

void write_pipeline_counters(benchmark::State& state, const FrameSums& sums, const NarrowCounters& before,
                             const NarrowCounters& after, const Warmup& warmup) {
  using benchmark::Counter;
  const auto per_frame = Counter::kAvgIterations;
  state.counters["candidate_pairs"] = Counter(sums.candidates, per_frame);
  state.counters["colliding_pairs"] = Counter(sums.colliding, per_frame);
  // Of candidate_pairs: those that kept last frame's answer, the narrow phase skipped (--static).
  state.counters["static_pairs"] = Counter(sums.static_pairs, per_frame);
  state.counters["broad_ms"] = Counter(1e3 * sums.broad, per_frame);
  state.counters["narrow_ms"] = Counter(1e3 * sums.narrow, per_frame);
  // Inside narrow_ms: the pipeline's check of the pairs' order (and sort, where needed).
  state.counters["result_ms"] = Counter(1e3 * sums.result, per_frame);
  write_profiles(state, sums.broad_profile, sums.narrow_profile);  // a phase's transfers are inside its time too
  const double triangle_tests = double(after.triangle_tests - before.triangle_tests);
  const double box_tests = double(after.box_tests - before.box_tests);
  const double pairs_tested = double(after.pairs_tested - before.pairs_tested);
  state.counters["triangle_tests"] = Counter(triangle_tests, per_frame);
  state.counters["box_tests"] = Counter(box_tests, per_frame);
  // Throughput on the narrow phase's own time; the share of candidates that collide; and the
  // seed's load imbalance: the slowest pair's tests (over the whole run) against the mean pair's.
  if (sums.narrow > 0) {
    state.counters["box_tests_per_s"] = box_tests / sums.narrow;
    state.counters["triangle_tests_per_s"] = triangle_tests / sums.narrow;
  }
  if (sums.candidates > 0) state.counters["colliding_share"] = sums.colliding / sums.candidates;
  if (pairs_tested > 0 && box_tests + triangle_tests > 0)
    state.counters["load_imbalance"] = double(after.max_pair_tests) * pairs_tested / (box_tests + triangle_tests);
  state.counters["pairs_on_device"] = sums.on_device ? 1 : 0;
  // Chained, broad_ms is the broad phase's queueing: its device work is inside narrow_ms.
  state.counters["phases_chained"] = sums.chained ? 1 : 0;
  if (triangle_tests > 0) {
    state.counters["escalated_share"] = double(after.escalated_tests - before.escalated_tests) / triangle_tests;
    state.counters["refined_share"] = double(after.refined_tests - before.refined_tests) / triangle_tests;
  }
  state.counters["candidate_pairs_all_frames"] = warmup.candidates;
  state.counters["colliding_pairs_all_frames"] = warmup.colliding;
  state.counters["warmup_s"] = warmup.seconds;
}

// The scene simulated with its motion on the device: each timed frame moves the objects (one
// kernel, ahead of the broad phase on the device) and detects; the frames go on from the scene's
// last, the walls keeping the Brownian scene as crowded as it started. A scene under gravity (a
// pile) starts again from its first frame after each of its scene.frames: objects pressed down frame
// after frame sink into each other deeper than the elastic response pushes them back (fast ones
// until the pile is one heap), so its frames stay the scene's first ones, as its replay's.
void run_device_motion_case(benchmark::State& state, const BenchCase& c) {
#if COLLIDE_HAVE_CUDA
  const SceneDescription scene = c.scene_source ? *c.scene_source() : make_brownian(c.scene);
  const SceneGeometry unmodelled = scene.geometry();
  SceneGeometry modelled;
  const SceneGeometry& geometry = case_geometry(c, unmodelled, modelled);
  const auto setup_start = std::chrono::steady_clock::now();
  Pipeline pipeline(geometry, c.config);
  state.counters["setup_s"] = seconds_since(setup_start);
  pipeline.require_resident_poses();
  std::optional<DeviceMotion> motion;
  motion.emplace(scene);
  const bool restarts = scene.gravity.x != 0 || scene.gravity.y != 0 || scene.gravity.z != 0;
  FrameStats stats;
  std::size_t frame = 0;  // the frame about to be detected, counted from the motion's last start
  // A frame: the step, the detection and the response (or, motion:resident, the detection alone:
  // the step has finished when its clock starts). Its time leaves out the reading of its stats
  // (the phases' and the motion's timing events), between the detection and the response, and
  // the motion's restart.
  auto detect_next = [&] {
    if (restarts && frame == scene.frames) {
      motion.emplace(scene);
      frame = 0;
    }
    auto start = std::chrono::steady_clock::now();
    if (frame > 0) motion->advance(frame - 1);
    if (!c.time_motion) {
      motion->wait();
      start = std::chrono::steady_clock::now();
    }
    std::vector<Pair> pairs = pipeline.detect_resident(motion->poses());
    double seconds = seconds_since(start);
    stats = pipeline.last_frame_stats();
    // Complete: the frame waited for its poses. Read before a response starts the next step's timing.
    motion->time_frame(stats, c.time_motion);
    if (scene.response == ResponseModel::Elastic) {
      const auto respond_start = std::chrono::steady_clock::now();
      motion->respond(pairs);
      if (c.time_motion) seconds += seconds_since(respond_start);
    }
    ++frame;
    return std::pair{pairs.size(), seconds};
  };
  Warmup warmup;  // its answer is not kept: nothing here checks it against an oracle
  for (std::size_t f = 0; f < scene.frames; ++f) {
    warmup.colliding += double(detect_next().first);
    warmup.candidates += double(stats.candidates);
  }
  warmup.seconds = seconds_since(setup_start);
  const NarrowCounters before = pipeline.counters();
  FrameSums sums;
  for (auto _ : state) {
    const auto [pairs, seconds] = detect_next();
    state.SetIterationTime(seconds);
    sums.add(stats, pairs);
  }
  scene_counters(state, geometry, scene.frames, c, shape_of(geometry));
  state.counters["motion_device_ms"] = benchmark::Counter(1e3 * sums.motion, benchmark::Counter::kAvgIterations);
  // The frame's span on the device: where it falls short of the frame, the device sat idle (the
  // host's launches before it, its wake-up and work after it); where it passes the phases' device
  // times, the device's gaps between phases.
  state.counters["frame_device_ms"] = benchmark::Counter(1e3 * sums.span, benchmark::Counter::kAvgIterations);
  state.counters["motion_on_device"] = 1;
  write_pipeline_counters(state, sums, before, pipeline.counters(), warmup);
#else
  (void)c;
  state.SkipWithError("--motion device needs a build with CUDA");
#endif
}

// A Python peer: its program detects every frame once (its answer, checked against the oracle),
// then times the case's iterations, replaying the frames forth and back; each iteration takes one
// of its times. Its pairs never reach the harness inside a timed frame.
void run_python_peer_case(benchmark::State& state, const BenchCase& c, const Replay& replay) {
  const auto setup_start = std::chrono::steady_clock::now();
  const PeerAnswer answer = run_python_peer(find_python_peer(c.python_peer), peer_environment(), replay,
                                            c.config.options.precision, std::size_t(c.iterations));
  // The program's whole run: its start, the scene's upload, its kernels' compilation, the warm-up
  // pass and the timed frames.
  state.counters["setup_s"] = seconds_since(setup_start);
  std::size_t timed = 0;
  for (auto _ : state) state.SetIterationTime(answer.seconds[timed++ % answer.seconds.size()]);
  double colliding = 0;
  for (const auto& frame : answer.frames) colliding += double(frame.size());
  scene_counters(state, replay, c);
  state.counters["colliding_pairs_all_frames"] = colliding;
  state.counters["pairs_on_device"] = 1;
  state.counters["motion_on_device"] = 0;
  count_errors(state, c, replay, answer.frames);
}

void run_case(benchmark::State& state, const BenchCase& c, SceneCache& cache) {
  if (!c.python_peer.empty()) {
    set_stage("benchmarking %s with the Python peer %s", c.scene_part().c_str(), c.python_peer.c_str());
    return run_python_peer_case(state, c, cache.get(c));
  }
  set_stage("benchmarking %s with %s and %s", c.scene_part().c_str(), c.config.broad.c_str(),
            c.config.narrow.empty() ? "no narrow phase" : c.config.narrow.c_str());
  if (c.device_motion) return run_device_motion_case(state, c);
  const Replay& replay = cache.get(c);
  if (c.config.narrow.empty()) return run_broad_case(state, c, replay);
  const auto setup_start = std::chrono::steady_clock::now();
  // A replay of one frame times that frame again and again: the objects would count as unmoved, and
  // every pair would come from the frame before (--static). Each timed frame detects it afresh.
  PipelineConfig config = c.config;
  if (replay.frame_count() < 2) config.options.keep_unmoved = false;
  SceneGeometry modelled;
  const SceneGeometry& geometry = case_geometry(c, replay.geometry, modelled);
  Pipeline pipeline(geometry, config);
  const PinnedPoses pinned(replay.poses, pipeline.uploads_ahead(), config.options.pose_upload);
  // The set-up apart from the frames: the strategies' preparation of the meshes (trees built once)
  // and the poses' registration with the device.
  state.counters["setup_s"] = seconds_since(setup_start);
  if (pipeline.uploads_ahead()) state.counters["poses_pinned"] = pinned.pinned() ? 1 : 0;
  const std::size_t frames = replay.frame_count();
  FrameStats stats;
  Warmup warmup;
  std::size_t step = frames;  // the timed frames continue backwards from the last frame
  // Each frame is told the next (a replay knows it): the answers checked are those of the frames
  // whose poses went up ahead (--upload-ahead), as the timed ones.
  for (std::size_t f = 0; f < frames; ++f) {
    const std::span<const Pose> next = replay.frame(f + 1 < frames ? f + 1 : pingpong(step, frames));
    warmup.answer.push_back(pipeline.detect(pinned.frame(replay.frame(f), next), &stats));
    warmup.colliding += double(warmup.answer.back().size());
    warmup.candidates += double(stats.candidates);
  }
  warmup.seconds = seconds_since(setup_start);
  const NarrowCounters before = pipeline.counters();
  FrameSums sums;
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const std::span<const Pose> poses = replay.frame(pingpong(step, frames));
    ++step;
    const std::size_t pairs = pipeline.detect(pinned.frame(poses, replay.frame(pingpong(step, frames)))).size();
    state.SetIterationTime(seconds_since(start));
    // Outside the frame's time: the phases' profiles read their timing events.
    stats = pipeline.last_frame_stats();
    sums.add(stats, pairs);
  }
  scene_counters(state, geometry, frames, c, c.model.enabled ? case_shape(replay, geometry) : shape_of(replay));
  write_pipeline_counters(state, sums, before, pipeline.counters(), warmup);
  if (!c.extreme.empty() || c.count_errors) count_errors(state, c, replay, warmup.answer);
}

// Progress on stderr while Google Benchmark writes the JSON file: a bar with the ETA on a terminal,
// one plain line per benchmark otherwise.
class ProgressReporter : public benchmark::BenchmarkReporter {
 public:
  ProgressReporter(std::size_t total, std::string out) : total_(total), out_(std::move(out)), terminal_(isatty(2)) {}

  bool ReportContext(const Context&) override {
    std::fprintf(stderr, "%zu benchmarks; results go to %s (those done so far to %s.incomplete while it runs)\n",
                 total_, out_.c_str(), out_.c_str());
    start_ = std::chrono::steady_clock::now();
    return true;
  }

  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& run : runs) {
      if (run.run_type != Run::RT_Iteration) continue;
      // A benchmark's repetitions count once: total_ counts benchmarks.
      if (run.benchmark_name() != last_) ++done_;
      last_ = run.benchmark_name();
      const double elapsed = seconds_since(start_);
      const double eta = done_ < total_ ? elapsed / double(done_) * double(total_ - done_) : 0.0;
      const double per_frame_us = run.GetAdjustedRealTime() * (run.time_unit == benchmark::kMillisecond ? 1e3 : 1.0);
      if (terminal_) {
        const int width = 30, filled = int(double(width) * double(done_) / double(std::max<std::size_t>(total_, 1)));
        std::fprintf(stderr, "\r[%.*s%*s] %zu/%zu  ETA %3.0f s  %-60.60s", filled, "##############################",
                     width - filled, "", done_, total_, eta, run.benchmark_name().c_str());
      } else {
        const std::string repetition = run.repetitions > 1 ? " repetition " + std::to_string(run.repetition_index + 1) +
                                                                 " of " + std::to_string(run.repetitions)
                                                           : "";
        std::fprintf(stderr, "[%zu/%zu] %s%s: %.1f us/frame%s (ETA %.0f s)\n", done_, total_,
                     run.benchmark_name().c_str(), repetition.c_str(), per_frame_us, run.error_occurred ? " ERROR" : "",
                     eta);
      }
    }
  }

  void Finalize() override {
    if (terminal_) std::fprintf(stderr, "\n");
  }

 private:
  std::size_t total_, done_ = 0;
  std::string out_, last_;
  bool terminal_;
  std::chrono::steady_clock::time_point start_;
};

// What the harness adds to Google Benchmark's JSON: each row's resolved parameters (`params`, by the
// row's run name) and, in the context, every strategy of the run with its option schema and policy.
struct Annotations {
  std::map<std::string, nlohmann::json> params;  // by reported name
  nlohmann::json strategies = nlohmann::json::object();

  void annotate(nlohmann::json& doc) const {
    for (nlohmann::json& row : doc["benchmarks"]) {
      const auto it = params.find(row.value("run_name", row.value("name", "")));
      if (it != params.end()) row["params"] = it->second;
    }
    doc["context"]["strategies"] = strategies;
  }
};

nlohmann::json schema_json(const OptionSchema& schema) {
  nlohmann::json out = nlohmann::json::array();
  for (const OptionSpec& spec : schema) {
    nlohmann::json o{
        {"name", spec.name}, {"default", spec.default_value}, {"case_key", spec.key()}, {"help", spec.help}};
    if (spec.choices.empty()) o["range"] = {spec.min, spec.max};
    else o["choices"] = spec.choices;
    out.push_back(o);
  }
  return out;
}

template <class Strategy>
nlohmann::json strategy_json(const Strategy& s, const char* phase) {
  return {{"phase", phase},
          {"device", s.device == Device::Gpu ? "gpu" : "cpu"},
          {"options", schema_json(s.options)},
          {"policy", s.policy ? s.policy() : nlohmann::json::object()}};
}

Annotations annotations_of(const std::string& suite, const std::vector<BenchCase>& cases) {
  Annotations a;
  for (const BenchCase& c : cases) {
    a.params[c.reported_name(suite)] = c.params(suite);
    if (!c.python_peer.empty()) {
      a.strategies[c.python_peer] = {{"phase", "both"},
                                     {"device", c.peer_device},
                                     {"program", "bench/peers/" + find_python_peer(c.python_peer).program},
                                     {"version", c.peer_version},
                                     {"options", nlohmann::json::array()},
                                     {"policy", nlohmann::json::object()}};
      continue;
    }
    a.strategies[c.config.broad] = strategy_json(find_broad(c.config.broad), "broad");
    if (!c.config.narrow.empty()) a.strategies[c.config.narrow] = strategy_json(find_narrow(c.config.narrow), "narrow");
  }
  return a;
}

// Google Benchmark's JSON as nlohmann reads it: the aggregates of repetitions write statistics of
// a counter that are no number (the coefficient of variation of a counter that is 0 every time) as
// bare NaN or inf, which JSON lacks; they read as null.
nlohmann::json parse_benchmark_json(const std::string& text) {
  std::string clean;
  clean.reserve(text.size());
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      clean += c;
      if (c == '\\' && i + 1 < text.size()) clean += text[++i];
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    bool replaced = false;
    for (const char* word : {"-nan", "-NaN", "-inf", "-Infinity", "nan", "NaN", "inf", "Infinity"}) {
      const std::size_t length = std::strlen(word);
      if (text.compare(i, length, word) == 0) {
        clean += "null";
        i += length - 1;
        replaced = true;
        break;
      }
    }
    if (!replaced) clean += c;
  }
  return nlohmann::json::parse(clean, nullptr, /*allow_exceptions=*/false);
}

// The result file's writer (Google Benchmark's own JSON), which also leaves beside it, after each
// benchmark, a complete file of the benchmarks so far marked incomplete: a run killed by a time
// limit (the GPU machine's calls have one) keeps what it measured, and says that it is not the
// whole suite. The harness removes it once the run ends.
class CheckpointingJsonReporter : public benchmark::JSONReporter {
 public:
  CheckpointingJsonReporter(std::string written, std::string checkpoint, std::size_t total,
                            const Annotations& annotations)
      : written_(std::move(written)), checkpoint_(std::move(checkpoint)), total_(total), annotations_(annotations) {}

  void ReportRuns(const std::vector<Run>& runs) override {
    JSONReporter::ReportRuns(runs);
    if (std::none_of(runs.begin(), runs.end(), [](const Run& r) { return r.run_type == Run::RT_Iteration; })) return;
    ++done_;
    GetOutputStream().flush();
    write_checkpoint();
  }

 private:
  void write_checkpoint() const {
    std::ifstream in(written_);
    const std::string so_far{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    // Each report is whole: only the benchmark list and the top object are open.
    nlohmann::json doc = parse_benchmark_json(so_far + "]}");
    if (doc.is_discarded() || !doc.contains("context")) {
      std::fprintf(stderr, "collide bench: warning: no checkpoint after benchmark %zu (%s does not close as JSON)\n",
                   done_, written_.c_str());
      return;
    }
    doc["context"]["incomplete"] = "the run stopped after " + std::to_string(done_) + " of its " +
                                   std::to_string(total_) + " benchmarks";
    annotations_.annotate(doc);
    const std::string temporary = checkpoint_ + ".tmp";
    std::ofstream file(temporary);
    file << doc.dump(2) << "\n";
    file.close();
    std::error_code error;  // a checkpoint is a convenience: its failure must not stop the run
    if (!file) {
      std::fprintf(stderr, "collide bench: warning: cannot write the checkpoint %s\n", temporary.c_str());
      std::filesystem::remove(temporary, error);  // no stray temporary beside the results
      return;
    }
    std::filesystem::rename(temporary, checkpoint_, error);  // never a half-written checkpoint
    if (error) {
      std::fprintf(stderr, "collide bench: warning: cannot write the checkpoint %s: %s\n", checkpoint_.c_str(),
                   error.message().c_str());
      std::filesystem::remove(temporary, error);
    }
  }

  std::string written_, checkpoint_;
  std::size_t total_, done_ = 0;
  const Annotations& annotations_;
};

/// Whether the Google Benchmark flags ask only for the list of cases.
bool lists_only(const std::vector<std::string>& flags) {
  for (const std::string& flag : flags)
    if (flag == "--benchmark_list_tests" || flag == "--benchmark_list_tests=true" || flag == "--benchmark_list_tests=1")
      return true;
  return false;
}

[[maybe_unused]] std::string sort_reference_name(const std::string& suite, uint32_t n) {  // CUDA builds only
  return suite + "/reference:cub-radix-sort-pairs/N:" + std::to_string(n);
}
[[maybe_unused]] std::string upload_reference_name(const std::string& suite, uint32_t n) {  // CUDA builds only
  return suite + "/reference:pose-upload/N:" + std::to_string(n);
}

std::string today() {
  const std::time_t now = std::time(nullptr);
  char buffer[16];
  std::strftime(buffer, sizeof buffer, "%Y-%m-%d", std::gmtime(&now));
  return buffer;
}

std::regex filter_regex(const std::string& filter) {
  try {
    return std::regex(filter.empty() ? ".*" : filter);
  } catch (const std::regex_error& e) {
    throw UnsupportedError("--filter '" + filter + "' is not a valid regular expression: " + e.what());
  }
}

// On the name either way, so that a name copied from a result file selects its benchmark.
bool selects(const std::regex& filter, const std::string& name, const std::string& reported_name) {
  return std::regex_search(name, filter) || std::regex_search(reported_name, filter);
}

std::vector<BenchCase> cases_selected(const Suite& suite, const std::regex& filter) {
  std::vector<BenchCase> cases;
  for (const BenchCase& c : suite.cases)
    if (selects(filter, c.name(suite.name), c.reported_name(suite.name))) cases.push_back(c);
  return cases;
}

}  // namespace

std::vector<BenchCase> select_cases(const Suite& suite, const std::string& filter) {
  return cases_selected(suite, filter_regex(filter));
}

std::string run_bench(const BenchOptions& options) {
  const Suite suite = options.user_scene() ? make_user_scene_suite(options) : make_suite(options.suite);
  for (const std::string& line : suite.modelled) std::fprintf(stderr, "%s\n", line.c_str());
  const Context context = machine_context();
  // The canonical run of a suite on a device is <out>/<device>/<suite>.json; a tagged or filtered
  // run, part of a suite or an experiment, goes beside it under a name of its own.
  const std::string device_dir = options.out_dir + "/" + context.device_slug();
  std::filesystem::create_directories(device_dir);
  const std::string tag = !options.tag.empty() ? options.tag : options.filter.empty() ? "" : "filtered";
  const std::string out = device_dir + "/" + suite.name + (tag.empty() ? "" : "-" + tag) + ".json";

  // Google Benchmark writes the file as it goes: a run cut short leaves it half written, so it is
  // written under a name of its own and takes the result's name only once every case has run.
  // Neither name ends in .json, so that no glob for results takes one for a whole run.
  const std::string partial = out + ".partial";
  const std::string checkpoint = out + ".incomplete";
  std::vector<std::string> args = {"collide-bench", "--benchmark_out=" + partial, "--benchmark_out_format=json"};
  args.push_back("--benchmark_min_time=" + std::to_string(options.min_time.value_or(suite.min_time)));
  for (const std::string& flag : options.extra)
    if (flag.rfind("--benchmark_out", 0) == 0)
      throw UnsupportedError("--benchmark=" + flag +
                             ": the output file is collide bench's own (choose its folder with --out-dir)");
  args.insert(args.end(), options.extra.begin(), options.extra.end());
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  int argc = int(argv.size());
  benchmark::Initialize(&argc, argv.data());
  if (benchmark::ReportUnrecognizedArguments(argc, argv.data())) throw UnsupportedError("unrecognized benchmark flags");

  std::string skipped;
  for (const auto& s : suite.skipped) skipped += (skipped.empty() ? "" : "\n") + s;
  const std::vector<std::pair<std::string, std::string>> facts = {
      {"suite", suite.name},
      {"suite_description", suite.description},
      {"gpu_name", context.gpu_name},
      {"gpu_sms", context.gpu_sms},
      {"gpu_driver", context.driver},
      {"cuda_runtime", context.cuda_runtime},
      {"cpu_model", context.cpu_model},
      // Google Benchmark's library_build_type is how its own library was built (Debian's reads
      // "debug"); this is the project's.
      {"collide_build_type", context.build_type},
      {"commit", context.commit},
      {"hardware_threads", std::to_string(hardware_threads())},  // what --threads 0 (the default) takes
      {"skipped", skipped},
      {"filter", options.filter},  // a filtered run holds only part of its suite
      {"tag", options.tag},
      // What a row without the param ran with: files from before it was the default were staged.
      {"upload_ahead_default", StrategyOptions{}.upload_ahead ? "on" : "off"}};
  for (const auto& [key, value] : facts) benchmark::AddCustomContext(key, value);

  if (suite.cases.empty()) {
    // Google Benchmark writes nothing when nothing is registered; the suite's file still records
    // the machine and why nothing ran, in the same layout.
    nlohmann::json doc{{"context", {{"date", today()}, {"strategies", nlohmann::json::object()}}},
                       {"benchmarks", nlohmann::json::array()}};
    for (const auto& [key, value] : facts) doc["context"][key] = value;
    std::ofstream(out) << doc.dump(2) << "\n";
    for (const auto& s : suite.skipped) std::fprintf(stderr, "skipped %s\n", s.c_str());
    return out;
  }

  // Filtered here rather than by Google Benchmark, so that a filter matching nothing is one clear error.
  const std::regex filter = filter_regex(options.filter);
  const std::vector<BenchCase> cases = cases_selected(suite, filter);

  auto cache = std::make_shared<SceneCache>();
  std::size_t registered = cases.size();
  for (const BenchCase& c : cases) {
    auto* b = benchmark::RegisterBenchmark(c.name(suite.name).c_str(),
                                           [c, cache](benchmark::State& state) { run_case(state, c, *cache); });
    b->UseManualTime()->Unit(benchmark::kMicrosecond);
    if (c.iterations > 0) b->Iterations(c.iterations);
  }
#if COLLIDE_HAVE_CUDA
  for (uint32_t n : suite.sort_references) {
    const std::string name = sort_reference_name(suite.name, n);
    if (!selects(filter, name, name + "/manual_time")) continue;  // manual time, as the cases
    benchmark::RegisterBenchmark(name.c_str(),
                                 [n](benchmark::State& state) {
                                   CubSortReference sort(n);
                                   sort.run();  // warm-up
                                   for (auto _ : state) state.SetIterationTime(sort.run());
                                   state.counters["objects"] = n;
                                 })
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond);
    ++registered;
  }
  for (uint32_t n : suite.upload_references) {
    const std::string name = upload_reference_name(suite.name, n);
    if (!selects(filter, name, name + "/manual_time")) continue;
    benchmark::RegisterBenchmark(name.c_str(),
                                 [n](benchmark::State& state) {
                                   PoseUploadReference upload(n);
                                   upload.run();  // warm-up
                                   double seconds = 0;
                                   for (auto _ : state) {
                                     const double t = upload.run();
                                     state.SetIterationTime(t);
                                     seconds += t;
                                   }
                                   state.counters["objects"] = n;
                                   state.counters["bytes"] = double(upload.bytes());
                                   state.counters["bus_gb_per_s"] = seconds > 0
                                                                        ? 1e-9 * double(upload.bytes()) *
                                                                              double(state.iterations()) / seconds
                                                                        : 0;
                                 })
        ->UseManualTime()
        ->Unit(benchmark::kMicrosecond);
    ++registered;
  }
#endif
  if (registered == 0)
    throw UnsupportedError("no benchmark of suite '" + suite.name + "' matches '" + options.filter +
                           "' (a case's name, with or without the /iterations:N/manual_time that results add)");
  Annotations annotations = annotations_of(suite.name, cases);
#if COLLIDE_HAVE_CUDA
  for (uint32_t n : suite.sort_references) {
    const std::string name = sort_reference_name(suite.name, n);
    annotations.params[name + "/manual_time"] = {
        {"suite", suite.name}, {"reference", "cub-radix-sort-pairs"}, {"objects", n}};
  }
  for (uint32_t n : suite.upload_references)
    annotations.params[upload_reference_name(suite.name, n) + "/manual_time"] = {
        {"suite", suite.name}, {"reference", "pose-upload"}, {"objects", n}};
#endif
  ProgressReporter progress(registered, out);
  CheckpointingJsonReporter writer(partial, checkpoint, registered, annotations);
  benchmark::RunSpecifiedBenchmarks(&progress, &writer);  // opens and closes the file
  // A listing (--benchmark=--benchmark_list_tests) ran nothing: its empty file must not stand in
  // for, or replace, the day's results.
  if (lists_only(options.extra)) {
    std::filesystem::remove(partial);
    std::error_code error;
    std::filesystem::remove(device_dir, error);  // where the listing made it: only an empty folder goes
    benchmark::ClearRegisteredBenchmarks();
    benchmark::Shutdown();
    return "";
  }
  {
    std::ifstream in(partial);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    nlohmann::json doc = parse_benchmark_json(text);
    if (doc.is_discarded()) throw std::runtime_error(partial + ": Google Benchmark's output is no JSON");
    annotations.annotate(doc);
    std::ofstream(partial) << doc.dump(2) << "\n";
  }
  std::filesystem::rename(partial, out);
  std::filesystem::remove(checkpoint);  // the whole file now stands in place of any run's checkpoint
  benchmark::ClearRegisteredBenchmarks();
  benchmark::Shutdown();
  for (const auto& s : suite.skipped) std::fprintf(stderr, "skipped %s\n", s.c_str());
  return out;
}

}  // namespace collide::bench
