// collide: the command-line program. Subcommands: run, simulate, generate, census, list, demo, bench.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>

#include "bench/bench.hpp"
#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/precision_choice.hpp"
#include "collide/stage.hpp"
#include "generate.hpp"
#include "generators/meshes.hpp"
#include "output.hpp"
#include "pipeline/census.hpp"
#include "pipeline/model.hpp"
#include "pipeline/simulation.hpp"
#include "strategies/auto_choice.hpp"

namespace collide::cli {

std::string format_pairs(const RunResult& run, Format format, const PipelineConfig& config, std::size_t objects) {
  std::string out;
  if (format == Format::Text) {
    for (std::size_t f = 0; f < run.frames.size(); ++f)
      for (const Pair& p : run.frames[f])
        out += std::to_string(f) + ' ' + std::to_string(p.i) + ' ' + std::to_string(p.j) + '\n';
    return out;
  }
  nlohmann::json pairs = nlohmann::json::array();
  for (std::size_t f = 0; f < run.frames.size(); ++f)
    for (const Pair& p : run.frames[f]) pairs.push_back({f, p.i, p.j});
  const nlohmann::json doc{{"objects", objects},
                           {"frames", run.frames.size()},
                           {"broad", config.broad},
                           {"narrow", config.narrow},
                           {"precision", to_string(config.options.precision)},
                           {"pairs", std::move(pairs)}};
  return doc.dump() + "\n";
}

Progress::Progress(std::size_t frames, bool quiet) : frames_(frames), quiet_(quiet), terminal_(isatty(STDERR_FILENO)) {}

void Progress::frame_done(std::size_t frame) {
  if (quiet_) return;
  if (terminal_) {
    std::fprintf(stderr, "\rframe %zu/%zu", frame + 1, frames_);
  } else if (frame + 1 >= next_report_) {
    std::fprintf(stderr, "frame %zu/%zu\n", frame + 1, frames_);
    next_report_ = frame + 1 + std::max<std::size_t>(1, frames_ / 4);
  }
}

void Progress::finish() {
  if (!quiet_ && terminal_) std::fprintf(stderr, "\n");
}

void print_summary(const RunResult& run, const PipelineConfig& config, double seconds) {
  std::size_t pairs = 0, candidates = 0, kept = 0;
  double broad = 0, narrow = 0;
  for (std::size_t f = 0; f < run.frames.size(); ++f) {
    pairs += run.frames[f].size();
    candidates += run.stats[f].candidates;
    kept += run.stats[f].static_pairs;
    broad += run.stats[f].broad_seconds;
    narrow += run.stats[f].narrow_seconds;
  }
  const double frames = double(std::max<std::size_t>(run.frames.size(), 1));
  const std::string kept_part = kept ? " (" + std::to_string(kept) + " answered as the frame before: --static)" : "";
  std::fprintf(stderr,
               "%zu frames: %zu colliding pairs of %zu candidates%s; broad %s %.3f ms/frame, narrow %s (%s) %.3f "
               "ms/frame; %.2f s in all\n",
               run.frames.size(), pairs, candidates, kept_part.c_str(), config.broad.c_str(), 1e3 * broad / frames,
               config.narrow.c_str(), std::string(to_string(config.options.precision)).c_str(), 1e3 * narrow / frames,
               seconds);
}

namespace {

struct StrategyFlags {
  PipelineConfig config;
  std::string precision = "double", tri_test = "sat", bounds = "cube", format = "text", graphs = "on", chain = "on",
              frame = "object", static_objects = "on", upload_ahead = "on", pose_upload = "affine";
  /// The strategies' own options, one flag each, made from their declarations (declared_options).
  std::vector<std::pair<std::string, CLI::Option*>> own_flags;
  std::vector<CLI::Option*> case_flags;  ///< the flags add_shared_to added
  GivenOptions own_values;
  double tolerance = 1e-3;
  bool quiet = false;

  /// The flags of every command that detects (run, simulate, generate).
  void add_to(CLI::App* app) {
    app->add_option("--broad", config.broad, "broad-phase strategy (collide list), or auto: picked for the scene")
        ->capture_default_str();
    app->add_option("--narrow", config.narrow, "narrow-phase strategy (collide list), or auto: picked for the scene")
        ->capture_default_str();
    add_shared_to(app, false);
    app->add_option("--format", format, "output format")->check(CLI::IsMember({"text", "json"}))->capture_default_str();
    app->add_flag("--quiet,-q", quiet, "no progress or summary on stderr");
  }

  /// The options the strategies share and their own; `bench`: those a benchmark case takes and
  /// names (no auto precision, no pair buffer).
  void add_shared_to(CLI::App* app, bool bench) {
    const std::size_t before = app->get_options().size();
    std::vector<std::string> precisions = {"float", "double", "exact", "conservative", "filtered"};
    if (!bench) precisions.push_back("auto");
    app->add_option("--precision", precision,
                    "narrow-phase arithmetic; exact: CGAL's exact predicates on the double world coordinates; "
                    "conservative: double widened by its error bound, never missing a contact; filtered: the "
                    "exact answers, the conservative test deciding what it can (all three: every narrow phase "
                    "but the peers)" +
                        std::string(bench ? ""
                                          : "; auto: the cheapest whose error bound is within "
                                            "--tolerance, said on stderr"))
        ->check(CLI::IsMember(precisions))
        ->capture_default_str();
    if (!bench)
      app->add_option("--tolerance", tolerance,
                      "--precision auto: the widest gap or overlap that may be misjudged, as a fraction of the "
                      "scene's shortest triangle edge")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
    app->add_option("--frame", frame,
                    "float and double: compute in the first object's model frame (RAPID's way) or in world "
                    "coordinates (--narrow all-triangles)")
        ->check(CLI::IsMember({"object", "world"}))
        ->capture_default_str();
    app->add_option("--tri-test", tri_test, "triangle test: RAPID's separating axes or Moller's intervals")
        ->check(CLI::IsMember({"sat", "moller"}))
        ->capture_default_str();
    app->add_option("--bounds", bounds, "broad-phase boxes: V-Collide's cubes or tight boxes")
        ->check(CLI::IsMember({"cube", "tight"}))
        ->capture_default_str();
    app->add_option("--static", static_objects,
                    "an object whose pose is bit-identical to the previous frame's keeps its box (CPU broad "
                    "phases), and a candidate of two such objects keeps last frame's answer, exactly (GPU narrow "
                    "phases too, where the candidates stay on the device); off: everything afresh, for comparison")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app->add_option("--upload-ahead", upload_ahead,
                    "GPU phases replaying recorded poses: the poses registered with the device (or held in the "
                    "rigid form of --pose-upload), each frame's uploaded as it is and the next frame's while this "
                    "frame is detected; off: each frame's staged in its own time")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app->add_option("--pose-upload", pose_upload,
                    "GPU phases given poses by the host: how they cross the bus; affine (as the device reads them), "
                    "rigid (a quaternion, a translation and a scale in double: 64 of 112 bytes) or rigid-float (the "
                    "same in float: 32 bytes, the poses rounded to float); a frame with a pose that is no turning "
                    "similarity goes up affine")
        ->check(CLI::IsMember({"affine", "rigid", "rigid-float"}))
        ->capture_default_str();
    app->add_option("--block-size", config.options.block_size, "GPU strategies: threads per block (32 to 1024, by 32)")
        ->capture_default_str();
    if (!bench)
      app->add_option("--pair-capacity", config.options.pair_capacity, "GPU strategies: initial pair buffer (it grows)")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
    app->add_option("--graphs", graphs, "GPU strategies: replay each frame's device work as one CUDA graph")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    app->add_option("--chain", chain,
                    "a GPU broad phase feeding a GPU narrow phase (but gpu-bfs): queue the narrow phase's work "
                    "behind the broad phase's, one host wait a frame instead of two")
        ->check(CLI::IsMember({"on", "off"}))
        ->capture_default_str();
    for (const DeclaredOption& d : declared_options()) {
      std::string who;
      for (const std::string& name : d.strategies) who += (who.empty() ? "" : ", ") + name;
      CLI::Option* flag = app->add_option("--" + d.spec.name, own_values[d.spec.name],
                                          d.spec.help + " [" + d.spec.domain() + "; default " + d.spec.default_value +
                                              "; " + who + "]");
      own_flags.emplace_back(d.spec.name, flag);
    }
    const std::vector<CLI::Option*> added = app->get_options();
    case_flags.assign(added.begin() + std::ptrdiff_t(before), added.end());
  }

  /// The options as given, `--precision auto` standing as double; of the strategies' own, only
  /// those given (each strategy resolves its own defaults).
  StrategyOptions options() const {
    StrategyOptions o = config.options;
    o.precision = precision == "auto" ? Precision::Double : *parse_precision(precision);
    o.triangle_test = tri_test == "moller" ? TriTest::Moller : TriTest::Sat;
    o.bounds = bounds == "tight" ? BoundsKind::Tight : BoundsKind::Cube;
    o.frame = frame == "world" ? Frame::World : Frame::Object;
    o.graphs = graphs == "on";
    o.chain_phases = chain == "on";
    o.keep_unmoved = static_objects == "on";
    o.upload_ahead = upload_ahead == "on";
    o.pose_upload = *parse_pose_upload(pose_upload);
    for (const auto& [name, flag] : own_flags)
      if (flag->count()) o.values[name] = own_values.at(name);
    return o;
  }

  /// The first shared or own option given on the command line, or null.
  const CLI::Option* given_option() const {
    for (const CLI::Option* flag : case_flags)
      if (flag->count()) return flag;
    return nullptr;
  }

  /// `extent` decides `--precision auto`, `shape` `--broad auto` and `--narrow auto`; without them
  /// (no scene read yet) auto stands as double, and as the picks for an empty scene.
  PipelineConfig resolved(const SceneExtent* extent = nullptr, const SceneShape* shape = nullptr) const {
    PipelineConfig c = config;
    if (c.broad == kAutoStrategy || c.narrow == kAutoStrategy) {
      SceneShape seen = shape ? *shape : SceneShape{};
      seen.world_frame = frame == "world";
      const StrategyChoice choice = choose_strategies(c.broad, c.narrow, seen, device_available(Device::Gpu));
      c.broad = choice.broad;
      c.narrow = choice.narrow;
      if (shape && !quiet) std::fprintf(stderr, "%s\n", choice.why.c_str());
    }
    c.options = options();
    // Unknown names, and options neither strategy takes, fail before any file is read.
    const BroadStrategy& broad = find_broad(c.broad);
    const NarrowStrategy& narrow = find_narrow(c.narrow);
    check_options_known(c.options.values, broad, &narrow);
    OptionValues(broad.options, c.options.values, broad.name);  // a value outside its domain: one clear error
    OptionValues(narrow.options, c.options.values, narrow.name);
    if (precision == "auto" && extent) {
      const bool has_filtered = std::find(narrow.precisions.begin(), narrow.precisions.end(), Precision::Filtered) !=
                                narrow.precisions.end();
      PrecisionChoice choice = choose_precision(*extent, tolerance, has_filtered);
      // A narrow phase without float (spheres) takes double where float would do.
      if (choice.precision == Precision::Float &&
          std::find(narrow.precisions.begin(), narrow.precisions.end(), Precision::Float) == narrow.precisions.end()) {
        choice.precision = Precision::Double;
        choice.why = "double (this narrow phase has no float mode), where " + choice.why;
      }
      c.options.precision = choice.precision;
      if (!quiet) std::fprintf(stderr, "precision auto: %s\n", choice.why.c_str());
    }
    return c;
  }
  Format output_format() const { return format == "json" ? Format::Json : Format::Text; }
};

// --model, as run, simulate and bench take it: the meshes modelled before anything is detected.
void add_model_option(CLI::App* app, std::string& model, const std::string& bench_part = "") {
  app->add_option("--model", model,
                  "off; auto (each mesh by the simplest shape it is exactly: a mesh tiling an axis-aligned box is "
                  "that box, which --narrow shapes decides; a tessellation is no sphere); or tolerance=EPS (also a "
                  "mesh whose surface lies within EPS of its bounding sphere's radius from it is taken as that "
                  "sphere, which --narrow spheres or shapes decides); each replacement said on stderr" +
                      bench_part)
      ->capture_default_str();
}

void say_modelled(const std::vector<std::string>& lines, bool quiet) {
  if (quiet) return;
  for (const std::string& line : lines) std::fprintf(stderr, "%s\n", line.c_str());
}

int command_run(const std::string& mesh, const std::string& trans, std::size_t objects, std::size_t frames,
                const std::string& model, const StrategyFlags& flags) {
  flags.resolved();  // bad flags fail before any file is read
  const ModelChoice modelled = parse_model(model);
  set_stage("reading %s and %s", mesh.c_str(), trans.c_str());
  objects = recorded_object_count(trans, objects);
  Replay replay = load_vcollide(mesh, trans, objects, frames);
  set_stage("modelling the meshes (--model %s)", model.c_str());
  say_modelled(model_shapes(replay.geometry, modelled), flags.quiet);
  const SceneExtent extent = extent_of(replay);
  const SceneShape shape = shape_of(replay);
  const PipelineConfig config = flags.resolved(&extent, &shape);
  const auto start = std::chrono::steady_clock::now();
  Progress progress(replay.frame_count(), flags.quiet);
  const RunResult run = run_replay(replay, config, trans, [&](std::size_t f) { progress.frame_done(f); });
  progress.finish();
  set_stage("writing the pairs to standard output");
  std::cout << format_pairs(run, flags.output_format(), config, objects) << std::flush;
  if (!flags.quiet)
    print_summary(run, config, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

void write_replay_files(const Replay& replay, const std::string& mesh_path, const std::string& trans_path) {
  if (!mesh_path.empty()) {
    set_stage("writing %s", mesh_path.c_str());
    write_vcollide_meshes(mesh_path, vcollide_blocks(replay.geometry));
  }
  if (!trans_path.empty()) {
    set_stage("writing %s", trans_path.c_str());
    write_vcollide_poses(trans_path, replay.poses, replay.geometry.object_count());
  }
}

int command_simulate(const std::string& scene_path, const std::string& write_mesh, const std::string& write_trans,
                     const std::string& motion, const std::string& model, const StrategyFlags& flags) {
  flags.resolved();
  const ModelChoice modelled = parse_model(model);
  set_stage("reading %s", scene_path.c_str());
  const SceneDescription scene = read_scene_json(scene_path, mesh_from_spec);
  std::optional<SceneGeometry> geometry;  // with --model; without, simulate makes the scene's own
  if (modelled.enabled) {
    set_stage("modelling the meshes (--model %s)", model.c_str());
    geometry = scene.geometry();
    say_modelled(model_shapes(*geometry, modelled), flags.quiet);
  }
  const SceneExtent extent = extent_of(scene);
  const SceneShape shape = shape_of(geometry ? *geometry : scene.geometry());
  const PipelineConfig config = flags.resolved(&extent, &shape);
  SimulationOptions options;
  options.geometry = geometry ? &*geometry : nullptr;
  options.motion = motion == "device" ? MotionDevice::Device : MotionDevice::Host;
  options.record_poses = !write_trans.empty();  // a million objects' poses are 112 MB a frame
  const auto start = std::chrono::steady_clock::now();
  Progress progress(scene.frames, flags.quiet);
  const SimulationResult sim = simulate(scene, config, options, [&](std::size_t f) { progress.frame_done(f); });
  progress.finish();
  write_replay_files(sim.replay, write_mesh, write_trans);
  set_stage("writing the pairs to standard output");
  std::cout << format_pairs(sim.run, flags.output_format(), config, scene.objects.size()) << std::flush;
  if (!flags.quiet)
    print_summary(sim.run, config, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  return 0;
}

struct CensusFlags {
  std::string scene_path, broad = "cell-sweep", precision = "double", tri_test = "sat", bounds = "cube";
  std::size_t frames = 0;  // 0: every frame of the scene
};

// The scene's frames as the census walks them: its recorded motion, or, where a response makes the
// motion depend on detection, a CPU simulation's poses (its broad phase, all-triangles in double).
Replay census_frames(SceneDescription scene, const CensusFlags& c, const PipelineConfig& config) {
  if (c.frames) scene.frames = std::min(scene.frames, c.frames);
  if (scene.response == ResponseModel::None) return record_motion(scene);
  PipelineConfig simulated = config;
  simulated.narrow = kReferenceNarrow;
  simulated.options.precision = Precision::Double;
  return simulate(scene, simulated).replay;
}

int command_census(const CensusFlags& c) {
  PipelineConfig config;
  config.broad = c.broad;
  config.options.bounds = c.bounds == "tight" ? BoundsKind::Tight : BoundsKind::Cube;
  const Precision precision = *parse_precision(c.precision);
  const TriTest test = c.tri_test == "moller" ? TriTest::Moller : TriTest::Sat;
  set_stage("reading %s", c.scene_path.c_str());
  const SceneDescription scene = read_scene_json(c.scene_path, mesh_from_spec);
  set_stage("recording the motion of %s", c.scene_path.c_str());
  const Replay replay = census_frames(scene, c, config);
  std::unique_ptr<BroadPhase> broad = find_broad(c.broad).make(config.options);
  broad->prepare(replay.geometry);
  CensusWalk walk(replay.geometry, precision, test);
  std::vector<Pair> candidates;
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    set_stage("counting frame %zu of %zu", f, replay.frame_count());
    broad->find_pairs(replay.frame(f), candidates);
    walk.add_frame(replay.frame(f), candidates);
  }
  const WalkCensus& census = walk.census();
  const double n = double(std::max<std::size_t>(census.candidates, 1));
  const LeafCensus& s = census.sums;
  const nlohmann::json per_candidate{{"rows", double(s.rows) / n},
                                     {"rows_kept", double(s.rows_kept) / n},
                                     {"box_overlaps", double(s.box_overlaps) / n},
                                     {"contacts", double(s.contacts) / n},
                                     {"walk_rows", double(s.walk_rows) / n},
                                     {"walk_rows_kept", double(s.walk_rows_kept) / n},
                                     {"walk_box_tests", double(s.walk_box_tests) / n},
                                     {"walk_full_tests", double(s.walk_full_tests) / n}};
  const nlohmann::json doc{{"scene", c.scene_path},
                           {"objects", replay.geometry.object_count()},
                           {"frames", census.frames},
                           {"broad", c.broad},
                           {"bounds", c.bounds},
                           {"precision", c.precision},
                           {"tri_test", c.tri_test},
                           {"candidates", census.candidates},
                           {"colliding", census.colliding},
                           {"per_candidate", per_candidate},
                           {"mean_walk_tests", census.mean_walk_tests()},
                           {"max_walk_tests", census.max_walk_tests}};
  std::cout << doc.dump(2) << "\n";
  return 0;
}

int command_list(bool with_options) {
  auto device = [](Device d) { return d == Device::Cpu ? "cpu" : "gpu"; };
  std::string gpu_why;
  const bool gpu_here = device_available(Device::Gpu, &gpu_why);
  auto here = [&](Device d) { return d == Device::Cpu || gpu_here ? "yes" : "no"; };
  std::printf("%-18s %-7s %-7s %-5s %s\n", "name", "phase", "device", "here", "what it does");
  auto print_options = [&](const OptionSchema& schema) {
    if (!with_options) return;
    for (const OptionSpec& o : schema)
      std::printf("%-18s   --%s %s (default %s)\n", "", o.name.c_str(), o.domain().c_str(), o.default_value.c_str());
  };
  for (const auto& s : broad_strategies()) {
    std::printf("%-18s %-7s %-7s %-5s %s\n", s.name.c_str(), "broad", device(s.device), here(s.device),
                s.summary.c_str());
    print_options(s.options);
  }
  for (const auto& s : narrow_strategies()) {
    std::printf("%-18s %-7s %-7s %-5s %s\n", s.name.c_str(), "narrow", device(s.device), here(s.device),
                s.summary.c_str());
    print_options(s.options);
  }
#if COLLIDE_HAVE_CUDA
  if (!gpu_here) std::printf("\nGPU strategies cannot run here: %s\n", gpu_why.c_str());
#else
  std::printf("\nGPU strategies: not in this build (configured without CUDA: no nvcc, or -DCOLLIDE_CUDA=OFF)\n");
#endif
  return 0;
}

// What `collide bench` measures: a suite, a scene file or a recorded run, one of them; the
// strategies and their options go with the user's own scene (a suite names its own).
void check_bench_inputs(const bench::BenchOptions& o, bool objects_given, const CLI::Option* option_given) {
  const bool run = !o.mesh_file.empty() || !o.trans_file.empty() || objects_given;
  if (run && (o.mesh_file.empty() || o.trans_file.empty()))
    throw UnsupportedError(
        "collide bench: a recorded run takes --mesh and --trans (and --objects for a "
        "text transform file), as collide run does");
  if (!o.scene_file.empty() && run)
    throw UnsupportedError("collide bench: --scene or --mesh/--trans: one scene at a time");
  if (!o.suite.empty() && (!o.scene_file.empty() || run))
    throw UnsupportedError(std::string("collide bench: --suite or ") + (run ? "--mesh/--trans" : "--scene") +
                           ": one or the other");
  if (o.user_scene()) return;
  if (!o.broad.empty() || !o.narrow.empty())
    throw UnsupportedError(
        "collide bench: --broad and --narrow go with --scene or --mesh/--trans (a suite "
        "names its own)");
  if (option_given)
    throw UnsupportedError("collide bench: " + option_given->get_name() +
                           " goes with --scene or --mesh/--trans (a suite names its cases' options)");
}

// Out of memory names no file and no frame: the stage record does. Both print with fprintf to
// unbuffered stderr from fixed buffers, so that reporting allocates nothing.
void print_error_while(const char* what, bool out_of_memory) {
  const char* stage = current_stage();
  if (!*stage) std::fprintf(stderr, "collide: error: %s\n", what);
  else if (out_of_memory) std::fprintf(stderr, "collide: error: %s while %s\n", what, stage);
  else std::fprintf(stderr, "collide: error: %s (while %s)\n", what, stage);
}

// An exception that escapes where none may (a parallel region, a destructor) ends the program
// through here: still one line and exit 3, never an abort and its core dump.
[[noreturn]] void on_terminate() {
  try {
    if (std::exception_ptr e = std::current_exception()) std::rethrow_exception(e);
    print_error_while("terminated", false);
  } catch (const std::bad_alloc&) {
    print_error_while("out of memory", true);
  } catch (const std::exception& e) {
    print_error_while(e.what(), false);
  } catch (...) {
    print_error_while("terminated by an unknown exception", false);
  }
  std::_Exit(3);
}

}  // namespace
}  // namespace collide::cli

int main(int argc, char** argv) {
  using namespace collide;
  using namespace collide::cli;
  const CLI::Validator kPositive(
      [](std::string& value) {
        try {
          std::size_t end = 0;
          if (std::stoll(value, &end) > 0 && end == value.size()) return std::string();
        } catch (const std::exception&) {
        }
        return "'" + value + "' is not a positive integer";
      },
      "POSITIVE");
  CLI::App app{"collide: N-body dynamic collision detection (V-Collide pipeline), strategies side by side"};
  app.require_subcommand(1);
  StrategyFlags run_flags, sim_flags, gen_flags;

  std::string mesh, trans;
  std::size_t objects = 0;
  CLI::App* run = app.add_subcommand("run", "detect collisions in a recorded V-Collide run (mesh + transform files)");
  run->add_option("--mesh", mesh, "V-Collide mesh file")->required();
  run->add_option("--trans", trans,
                  "V-Collide transform file, or a binary pose file (collide generate --pose-format "
                  "binary)")
      ->required();
  run->add_option("--objects", objects, "object count N (a binary pose file's header gives it; given, it must agree)")
      ->check(kPositive);
  std::size_t frames = 0;
  run->add_option("--frames", frames,
                  "frame count F: the transform file must hold exactly F frames of --objects (without it, an object "
                  "count that makes every object jump between frames, where another count makes them move "
                  "continuously, is refused)")
      ->check(kPositive);
  std::string model = "off";
  add_model_option(run, model);
  run_flags.add_to(run);

  std::string scene_path, write_mesh, write_trans, motion = "host";
  CLI::App* sim = app.add_subcommand("simulate",
                                     "simulate a JSON scene with motion and response, detecting every frame");
  sim->add_option("--scene", scene_path, "JSON scene file")->required();
  sim->add_option("--write-mesh", write_mesh, "also write the run's meshes as a V-Collide mesh file");
  sim->add_option(
      "--write-trans", write_trans,
      "also write the run's poses as a V-Collide transform file (a name ending in .poses: the binary pose file)");
  sim->add_option("--motion", motion,
                  "where the motion and the response are computed: on the device, no pose crosses the bus "
                  "(GPU broad and narrow phases that chain)")
      ->check(CLI::IsMember({"host", "device"}))
      ->capture_default_str();
  std::string sim_model = "off";
  add_model_option(sim, sim_model);
  sim_flags.add_to(sim);

  GenerateCommand generate(app, kPositive);
  gen_flags.config.broad = "cell-sweep";  // a fast CPU broad phase, for the scenes that must be simulated
  CLI::App* gen = generate.app();
  gen_flags.add_to(gen);

  CensusFlags census_flags;
  CLI::App* census =
      app.add_subcommand("census",
                         "count a JSON scene's narrow-phase work as all-triangles walks it (rows kept, box overlaps, "
                         "full tests up to the first contact), per candidate; JSON on stdout");
  census->add_option("--scene", census_flags.scene_path, "JSON scene file")->required();
  census->add_option("--frames", census_flags.frames, "only the scene's first frames")->check(kPositive);
  census->add_option("--broad", census_flags.broad, "broad-phase strategy giving the candidates")
      ->capture_default_str();
  census->add_option("--bounds", census_flags.bounds, "broad-phase boxes: V-Collide's cubes or tight boxes")
      ->check(CLI::IsMember({"cube", "tight"}))
      ->capture_default_str();
  census->add_option("--precision", census_flags.precision, "the walk's arithmetic")
      ->check(CLI::IsMember({"float", "double"}))
      ->capture_default_str();
  census
      ->add_option("--tri-test", census_flags.tri_test, "triangle test: RAPID's separating axes or Moller's intervals")
      ->check(CLI::IsMember({"sat", "moller"}))
      ->capture_default_str();

  bench::BenchOptions bench_options;
  bool list_suites = false;
  CLI::App* bench_cmd = app.add_subcommand("bench",
                                           "run a benchmark suite; writes Google Benchmark JSON under results/");
  std::string suite_list;
  for (const std::string& name : bench::suite_names()) suite_list += (suite_list.empty() ? "" : ", ") + name;
  bench_cmd->add_option("--suite", bench_options.suite, "one of: " + suite_list);
  bench_cmd
      ->add_option("--scene", bench_options.scene_file,
                   "a scene file (scene.json, as collide generate writes it) instead of a suite: each strategy pair "
                   "on it, with its errors against the oracle up to 262,144 objects (suite scene-<name>)")
      ->check(CLI::ExistingFile);
  bench_cmd->add_option("--mesh", bench_options.mesh_file,
                        "with --trans, a recorded V-Collide run instead of a suite, as collide run reads it: the mesh "
                        "file (suite replay-<name>)");
  bench_cmd->add_option("--trans", bench_options.trans_file,
                        "the run's transform file, or a binary pose file (collide generate --pose-format binary)");
  bench_cmd
      ->add_option("--objects", bench_options.objects,
                   "the run's object count N (a binary pose file's header gives it; given, it must agree)")
      ->check(kPositive);
  bench_cmd->add_option("--broad", bench_options.broad,
                        "with --scene or --mesh: the broad phases (several: --broad a --broad b; default every GPU "
                        "one, and cell-sweep)");
  bench_cmd->add_option("--narrow", bench_options.narrow,
                        "with --scene or --mesh: the narrow phases, none for the broad phase alone (default "
                        "gpu-all-triangles and gpu-dfs after a GPU broad phase, obb-tree after a CPU one)");
  bench_cmd
      ->add_option("--out-dir", bench_options.out_dir,
                   "results folder: the run goes to <out-dir>/<device>/<suite>.json (with --tag or --filter, "
                   "<suite>-<tag>.json)")
      ->capture_default_str();
  bench_cmd->add_option("--tag", bench_options.tag,
                        "names a run that is not the suite's canonical one (an experiment, part of a suite)");
  bench_cmd->add_option(
      "--filter", bench_options.filter,
      "only benchmarks whose name matches this regex (as results name them, or without their /manual_time)");
  bench_cmd->add_option("--min-time", bench_options.min_time, "seconds per benchmark (default: the suite's)");
  bench_cmd->add_flag("--list", list_suites, "list the suites");
  bench_cmd->add_option("--benchmark", bench_options.extra,
                        "a further Google Benchmark flag, e.g. --benchmark=--benchmark_repetitions=9");
  StrategyFlags bench_flags;  // with --scene or --mesh: every case takes them, its name says those not default
  bench_flags.add_shared_to(bench_cmd, true);
  std::string bench_model = "off";
  add_model_option(bench_cmd, bench_model,
                   "; with --scene or --mesh: every case (its name says the model), its errors counted against "
                   "the oracle on the meshes as they are");

  CLI::App* list = app.add_subcommand("list", "list every strategy: name, phase, device, whether it can run here");
  bool list_options = false;
  list->add_flag("--options", list_options, "also each strategy's own options, their values and defaults");
  std::size_t demo_frames = 20;
  CLI::App* demo = app.add_subcommand(
      "demo", "the default job: the earlier CUDA port's correctness scene and a strategy comparison");
  demo->add_option("--frames", demo_frames, "frames of the comparison scene")->check(kPositive)->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, like every other error, instead of CLI11's message plus a hint line.
    std::fprintf(stderr, "collide: error: %s (see collide --help)\n", e.what());
    return 2;  // a usage error, as a bad value found later is
  }
  std::set_terminate(on_terminate);
  try {
    if (run->parsed()) return command_run(mesh, trans, objects, frames, model, run_flags);
    if (sim->parsed()) return command_simulate(scene_path, write_mesh, write_trans, motion, sim_model, sim_flags);
    if (gen->parsed())
      return generate.run([&](const SceneExtent* extent) { return gen_flags.resolved(extent); }, gen_flags.quiet,
                          argv[0]);
    if (census->parsed()) return command_census(census_flags);
    if (list->parsed()) return command_list(list_options);
    if (bench_cmd->parsed()) {
      const CLI::Option* case_option = bench_flags.given_option();
      if (!case_option && bench_cmd->count("--model")) case_option = bench_cmd->get_option("--model");
      check_bench_inputs(bench_options, bench_cmd->count("--objects") > 0, case_option);
      bench_options.strategy_options = bench_flags.options();
      bench_options.model = parse_model(bench_model);
      if (list_suites || (bench_options.suite.empty() && !bench_options.user_scene())) {
        for (const auto& name : bench::suite_names())
          std::printf("%-10s %s\n", name.c_str(), bench::make_suite(name).description.c_str());
        return list_suites ? 0 : 2;
      }
      const std::string out = bench::run_bench(bench_options);
      if (!out.empty()) std::fprintf(stderr, "wrote %s\n", out.c_str());
      return 0;
    }
    if (demo->parsed()) return run_demo(demo_frames);
  } catch (const InputError& e) {
    std::fprintf(stderr, "collide: error: %s\n", e.what());
    return 2;
  } catch (const UnsupportedError& e) {
    std::fprintf(stderr, "collide: error: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    print_error_while("out of memory", true);
    return 3;
  } catch (const std::exception& e) {
    print_error_while(e.what(), false);
    return 3;
  }
  return 1;
}
