#pragma once
// The benchmark harness: suites of strategy x scene x size, run through Google Benchmark, written as
// its JSON (so tools/compare.py works on it) under results/.
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "generators/scenes.hpp"
#include "pipeline/model.hpp"
#include "pipeline/pipeline.hpp"

namespace collide::bench {

struct BenchCase {
  BrownianOptions scene;
  PipelineConfig config;  ///< an empty narrow name times the broad phase alone
  /// An extreme scene's name (generators/extreme.hpp) instead of the Brownian scene: the case then
  /// also counts its false negatives and positives against the exact oracle.
  std::string extreme = {};
  /// A Brownian case that also counts its false negatives and positives against the oracle.
  bool count_errors = false;
  /// The scene simulated with its motion on the device (simulate --motion device) instead of
  /// replayed: no pose crosses the bus. Each frame moves the objects and detects.
  bool device_motion = false;
  /// With device_motion: whether a frame's time takes in the step. Without (`motion:resident`),
  /// the clock starts once the step has written the poses: the frame from poses resident on the
  /// device to the pairs on the host (boxes, broad phase, narrow phase, the pairs' return).
  bool time_motion = true;
  int iterations = 0;  ///< timed frames; 0 lets Google Benchmark decide from the minimum time
  /// A Python peer (bench/python_peers.hpp) instead of a pipeline: config.broad and config.narrow
  /// both name it, config.options.precision is its precision; its version and device as its probe
  /// found them. It times its own frames (iterations of them).
  std::string python_peer = {};
  std::string peer_version = {}, peer_device = {};
  /// A scene of another family, or the user's own scene file, instead of the Brownian one, made
  /// when the case runs (a suite lists its cases without making their scenes): named `scene_label`
  /// in the case's name, with its size given here (T: the family's, or the largest mesh's).
  std::function<std::shared_ptr<const SceneDescription>()> scene_source = {};
  /// The user's recorded run (`collide bench --mesh --trans`) instead: its frames as recorded, named
  /// `scene_label` as a scene_source is.
  std::function<std::shared_ptr<const Replay>()> replay_source = {};
  std::string scene_label = {};
  std::size_t scene_objects = 0, scene_triangles = 0, scene_largest_mesh = 0;
  /// The scene's meshes modelled so (--model) for the pipeline; its errors, where counted, are
  /// against the oracle on the meshes as they are: what the model costs.
  ModelChoice model = {};
  /// Whether the scene is a scene_source's or a replay_source's, sized and named by its fields.
  bool labelled_scene() const { return scene_source || replay_source; }
  std::size_t objects() const;
  /// The T of the case's name: the family's, or the largest mesh's.
  std::size_t triangles() const;
  /// The largest mesh's triangles (what bounds a narrow phase's work a pair).
  std::size_t largest_mesh() const;
  /// The scene's part of the name: "scene:<label>/N:<objects>/T:<triangles>".
  std::string scene_part() const;
  std::string name(const std::string& suite) const;
  /// The case's resolved parameters, defaults included (a result row's `params`).
  nlohmann::json params(const std::string& suite) const;
  /// Whether a GPU phase of the case is given its poses by the host (a replay, not a peer).
  bool gpu_takes_host_poses() const;
  /// Whether those poses cross the bus in a form other than affine (--pose-upload).
  bool uploads_in_form() const;
  /// The name as Google Benchmark reports it in the result file: name() and its suffixes.
  std::string reported_name(const std::string& suite) const;
};

struct Suite {
  std::string name, description;
  double min_time = 0.5;  ///< seconds per benchmark
  std::vector<BenchCase> cases;
  std::vector<std::string> skipped;       ///< combinations not run, each with its reason
  std::vector<uint32_t> sort_references;  ///< sizes at which a bare CUB radix sort is timed too
  /// Sizes at which a bare upload of as many poses from pinned memory is timed too (the bus).
  std::vector<uint32_t> upload_references;
  std::size_t cpu_object_cap = 1u << 18;  ///< CPU strategies run up to this many objects
  /// The user's scene or run with --model: what the model replaced, a line a mesh, said on stderr
  /// before the cases run.
  std::vector<std::string> modelled;
};

const std::vector<std::string>& suite_names();
/// Throws UnsupportedError for an unknown suite.
Suite make_suite(const std::string& name);
/// Candidate pairs an object in a scene's first frame, as the CPU cell sweep finds them (cube bounds).
double candidates_per_object(const SceneDescription& scene);
/// The uniform Brownian scene of `objects` 24-triangle spheres with about as many candidate pairs an
/// object as `family`'s first frame (within 10%, where a volume fraction up to 0.95 reaches it; else
/// the nearest): the scenes suite's yardstick of a family's frame (`uniform-like-<family>`).
SceneDescription uniform_like(const SceneDescription& family, std::size_t objects, std::size_t frames);

struct BenchOptions {
  std::string suite;
  /// The user's own scene (a scene.json) instead of a suite: every requested strategy pair on it,
  /// as the suite `scene-<file's stem>`.
  std::string scene_file;
  /// Or the user's recorded V-Collide run, as `collide run` reads it: the suite `replay-<name>`.
  std::string mesh_file, trans_file;
  std::size_t objects = 0;                 ///< the run's objects; 0: a binary pose file's header gives them
  std::vector<std::string> broad, narrow;  ///< with a scene or run: the strategies (empty: the defaults)
  /// With a scene or run: what every case takes; of the strategies' own options (`values`, only
  /// those given), each case takes those its phases declare.
  StrategyOptions strategy_options = {};
  ModelChoice model = {};  ///< with a scene or run: every case's (--model)
  std::string out_dir = "results";
  std::string filter;              ///< a regex on case names (select_cases)
  std::string tag;                 ///< names a run that is not the suite's canonical one (<suite>-<tag>.json)
  std::optional<double> min_time;  ///< overrides the suite's
  std::vector<std::string> extra;  ///< further --benchmark_* flags

  /// Whether the run is of the user's own scene or recorded run rather than a suite.
  bool user_scene() const { return !scene_file.empty() || !mesh_file.empty() || !trans_file.empty(); }
};

/// The suite of the user's scene file or recorded run (BenchOptions::user_scene): each requested
/// strategy pair with the options given. Before any file is read, UnsupportedError for an unknown
/// strategy, an option none of them declares or a value outside its domain; then InputError for a
/// bad file, and UnsupportedError where no case is left to run here (each reason named).
Suite make_user_scene_suite(const BenchOptions& options);

/// The suite's cases whose name() or reported_name() matches the regular expression `filter`
/// (empty: all). Throws UnsupportedError where it is not one.
std::vector<BenchCase> select_cases(const Suite& suite, const std::string& filter);

/// Runs a suite; returns the path of the JSON written (empty where the flags only listed the
/// cases: nothing is written). Throws on failure.
std::string run_bench(const BenchOptions& options);

/// Machine and build facts recorded with every result.
struct Context {
  std::string gpu_name = "none", gpu_sms = "0", driver = "none", cuda_runtime = "none";
  std::string cpu_model, build_type, commit;
  std::string device_slug() const;  ///< for file names: the GPU's name, or "cpu"
};
Context machine_context();

}  // namespace collide::bench
