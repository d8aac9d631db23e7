// The suites. A strategy registered in strategies/registry.cpp joins every suite whose phase and
// device it fits; combinations that cannot finish in reasonable time are skipped with a reason.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <stdexcept>

#include "bench.hpp"
#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/scene_description.hpp"
#include "generators/extreme.hpp"
#include "generators/families.hpp"
#include "generators/meshes.hpp"
#include "pipeline/simulation.hpp"
#include "python_peers.hpp"

namespace collide::bench {
namespace {

std::string speed_name(Speed s) { return s == Speed::Fast ? "fast" : "slow"; }

BrownianOptions brownian(std::size_t objects, std::size_t triangles, Speed speed, std::size_t frames) {
  BrownianOptions o;
  o.objects = objects;
  o.triangles = triangles;
  o.speed = speed;
  o.frames = frames;
  return o;
}

PipelineConfig pair_of(const std::string& broad, const std::string& narrow) {
  PipelineConfig c;
  c.broad = broad;
  c.narrow = narrow;
  return c;
}

// The GPU broad phases a GPU narrow phase is measured after: the two sorting contenders, the
// small-N one, and the CPU baseline (candidates from the host). Every pairing is tested for
// equality; timing all 6 x 4 would double the suites for nothing new.
bool measured_before_gpu_narrow(const std::string& broad) {
  return broad == "gpu-cell-sweep" || broad == "gpu-radix" || broad == "gpu-brute" || broad == "linked-list";
}

// Broad x narrow pairs of the registry: every CPU narrow phase after every broad phase, GPU
// narrow phases after the broad phases above.
std::vector<PipelineConfig> every_pair() {
  std::vector<PipelineConfig> out;
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies())
      if (!b.peer && !n.peer && (n.device == Device::Cpu || measured_before_gpu_narrow(b.name)))
        out.push_back(pair_of(b.name, n.name));
  return out;
}

std::vector<std::string> option_choices(const NarrowStrategy& strategy, const std::string& option) {
  for (const OptionSpec& spec : strategy.options)
    if (spec.name == option) return spec.choices;
  throw std::logic_error(strategy.name + " declares no option " + option);
}

std::vector<std::string> gpu_narrow_names() {
  std::vector<std::string> out;
  for (const auto& n : narrow_strategies())
    if (n.device == Device::Gpu) out.push_back(n.name);
  return out;
}

// Frames for a scene: enough to replay coherent motion, few where one frame is already costly.
std::size_t frames_for(std::size_t objects) { return objects >= (1u << 20) ? 3 : objects >= (1u << 16) ? 6 : 24; }

// Predicted seconds a frame for CPU strategies (and the GPU brute force), from their complexity at the suites' density,
// so that hopeless combinations are skipped with a reason instead of running for hours.
std::optional<std::string> too_slow(const BenchCase& c, std::size_t cpu_cap) {
  const std::size_t n = c.objects(), t = c.largest_mesh();
  const auto& broad = find_broad(c.config.broad);
  if (c.config.broad == "gpu-brute" && n > (1u << 18)) return "gpu-brute is O(N^2): minutes a frame above 256K objects";
  const std::string cap_reason = "CPU strategies stop at " + std::to_string(cpu_cap) +
                                 " objects in this suite, so that it fits one GPU machine call";
  if (broad.device == Device::Cpu) {
    if (c.config.broad == "brute-force" && n > 16384)
      return "brute force is O(N^2): over 1 s a frame above 16K objects";
    if (c.config.broad == "linked-list" && n > 65536)
      return "linked-list's first frame stores every pair overlapping on one axis, O(N^5/3) at fixed density: "
             "tens of GB above 64K objects";
    // A 1-D sweep at fixed density tests about N^(2/3) neighbours per object: O(N^5/3) in all.
    // cell-sweep is O(N log N): the fair CPU contender at every size, so it runs at every size.
    if (c.config.broad != "cell-sweep") {
      if (n > (1u << 18))
        return "CPU broad phases take over 10 s a frame above 256K objects (the 1-D sweep is O(N^5/3) at fixed "
               "density)";
      if (n > cpu_cap) return cap_reason;
    }
  }
  if (c.config.narrow == "gpu-all-triangles" && t > 1536)
    return "gpu-all-triangles is O(T^2) a pair on one thread: seconds a frame above 1536 triangles";
  if (!c.config.narrow.empty() && find_narrow(c.config.narrow).device == Device::Cpu) {
    if (c.config.narrow == "all-triangles" && t > 400)
      return "all-triangles is O(T^2) a pair: over 1 s a frame above 400 triangles";
    if (n > (1u << 18)) return "CPU narrow phases take seconds a frame above 256K objects";
    if (n > cpu_cap) return cap_reason;
  }
  return std::nullopt;
}

bool registered(const std::string& name, bool broad) {
  const auto has = [&](const auto& table) {
    return std::any_of(table.begin(), table.end(), [&](const auto& s) { return s.name == name; });
  };
  return broad ? has(broad_strategies()) : has(narrow_strategies());
}

void add(Suite& suite, BenchCase c) {
  // A suite may name a strategy this build lacks (the GPU ones, built without CUDA).
  for (const auto& [name, broad] : {std::pair{c.config.broad, true}, std::pair{c.config.narrow, false}})
    if (!name.empty() && !registered(name, broad)) {
      suite.skipped.push_back(suite.name + ": " + name + ": not in this build (GPU strategies need CUDA)");
      return;
    }
  // Sweeps of a suite may cross (N = 1024, T = 24 is on both axes of scaling): each case runs once.
  const std::string name = c.name(suite.name);
  for (const BenchCase& existing : suite.cases)
    if (existing.name(suite.name) == name) return;
  std::string why_not;
  const bool broad_here = device_available(find_broad(c.config.broad).device, &why_not);
  const bool narrow_here = c.config.narrow.empty() || device_available(find_narrow(c.config.narrow).device, &why_not);
  if (!broad_here || !narrow_here) {
    suite.skipped.push_back(c.name(suite.name) + ": GPU strategy, and no GPU here (" + why_not + ")");
    return;
  }
  if (auto why = too_slow(c, suite.cpu_object_cap)) {
    suite.skipped.push_back(c.name(suite.name) + ": " + *why);
    return;
  }
  // A few frames on the CPU are seconds already. With the motion on the device a frame is a few
  // milliseconds, and the first ones after the warm-up run slower: twenty
  // (docs/decisions/twenty-frames-at-1m.md).
  if (c.objects() >= (1u << 18)) c.iterations = c.device_motion ? 20 : 2;
  suite.cases.push_back(std::move(c));
}

// A Python peer's case where its program runs here (the library importable, its device present),
// its frames timed by the program; otherwise skipped with the program's reason.
void add_python_peer(Suite& suite, BenchCase c, const PythonPeer& peer) {
  c.python_peer = peer.name;
  if (peer.max_objects && c.objects() > peer.max_objects) {
    suite.skipped.push_back(c.name(suite.name) + ": " + peer.why_max_objects);
    return;
  }
  const PeerProbe probe = probe_python_peer(peer, peer_environment());
  if (!probe.runs) {
    suite.skipped.push_back(c.name(suite.name) + ": " + probe.reason);
    return;
  }
  c.peer_version = probe.version;
  c.peer_device = probe.device;
  c.iterations = c.objects() >= (1u << 18) ? 10 : 30;
  suite.cases.push_back(std::move(c));
}

// A scene's cases: each strategy pair replayed (with its errors against the oracle where asked),
// and where both phases are on the GPU, also from poses resident on the device.
struct SceneCases {
  std::function<std::shared_ptr<const SceneDescription>()> source;
  std::string label;
  std::size_t objects = 0, triangles = 0, largest_mesh = 0;
  /// A recorded run instead of `source`: replayed only, having no motion to run on the device.
  std::function<std::shared_ptr<const Replay>()> replay = {};
  ModelChoice model = {};  ///< the meshes modelled so for the pipeline (BenchCase::model)
};

// A case of the scene with `config`: made when the case runs.
BenchCase scene_case(const SceneCases& scene, const PipelineConfig& config) {
  BenchCase c;
  c.scene_source = scene.source;
  c.replay_source = scene.replay;
  c.scene_label = scene.label;
  c.scene_objects = scene.objects;
  c.scene_triangles = scene.triangles;
  c.scene_largest_mesh = scene.largest_mesh;
  c.model = scene.model;
  c.config = config;
  return c;
}

void add_scene_cases(Suite& suite, const SceneCases& scene, const std::vector<PipelineConfig>& pairs,
                     bool count_errors) {
  for (const PipelineConfig& config : pairs) {
    BenchCase c = scene_case(scene, config);
    c.count_errors = count_errors;
    add(suite, c);  // a strategy this build lacks: skipped, with the reason
    if (!registered(config.broad, true) || (!config.narrow.empty() && !registered(config.narrow, false))) continue;
    // The GPU pipeline from poses resident on the device too, where the scene has a motion to run
    // there and both phases chain there (the narrow phase takes queued candidates, in a precision
    // it does not refine on the host).
    if (!scene.source || config.narrow.empty()) continue;
    const BroadStrategy& broad = find_broad(config.broad);
    const NarrowStrategy& narrow = find_narrow(config.narrow);
    const auto& refined = narrow.refines_on_host;
    const bool chains = broad.device == Device::Gpu && broad.offers.resident && narrow.device == Device::Gpu &&
                        narrow.takes.queued && config.options.chain_phases &&
                        std::find(refined.begin(), refined.end(), config.options.precision) == refined.end();
    if (chains) {
      c.count_errors = false;
      c.device_motion = true;
      c.time_motion = false;
      add(suite, c);
    }
  }
}

// The Python peers (python_peers.hpp) on a scene, in each precision they offer, their pairs
// checked against the oracle: skipped with the reason where a peer does not run here.
void add_scene_peers(Suite& suite, const SceneCases& scene) {
  for (const PythonPeer& peer : python_peers())
    for (Precision precision : peer.precisions) {
      BenchCase c = scene_case(scene, pair_of(peer.name, peer.name));
      c.config.options.precision = precision;
      c.count_errors = true;
      add_python_peer(suite, c, peer);
    }
}

Suite quick() {
  Suite s{"quick", "a few seconds: every strategy pair on one small Brownian scene (CI, Quick start)", 0.05, {}, {},
          {}};
  for (const auto& config : every_pair()) add(s, {brownian(256, 24, Speed::Slow, 8), config});
  return s;
}

Suite cuda_port() {
  Suite s{"cuda-port",
          "the earlier CUDA port's table: Brownian scenes, N in {1024, 2048, 4096} x T in {8, 24}, every strategy pair",
          0.3,
          {},
          {},
          {}};
  for (std::size_t n : {1024u, 2048u, 4096u})
    for (std::size_t t : {8u, 24u})
      for (const auto& config : every_pair()) add(s, {brownian(n, t, Speed::Slow, 24), config});
  return s;
}

Suite movement() {
  Suite s{"movement", "slow against fast motion, 4096 objects of 24 triangles: broad and narrow time apart",
          0.3,        {},
          {},         {}};
  for (Speed speed : {Speed::Slow, Speed::Fast})
    for (const auto& b : broad_strategies())
      if (!b.peer) add(s, {brownian(4096, 24, speed, 24), pair_of(b.name, "obb-tree")});
  return s;
}

Suite blocksize() {
  Suite s{"blocksize", "threads per block from 32 to 1024 for each GPU strategy (broad phase alone, 64K objects)",
          0.3,         {},
          {},          {}};
  bool any = false;
  for (const auto& b : broad_strategies())
    if (b.device == Device::Gpu) {
      any = true;
      for (int block : {32, 64, 128, 256, 512, 1024}) {
        PipelineConfig c = pair_of(b.name, "");
        c.options.block_size = block;
        add(s, {brownian(65536, 24, Speed::Slow, 12), c});
      }
    }
  if (!any) s.skipped.push_back("blocksize: no GPU strategy in this build");
  return s;
}

Suite launches() {
  Suite s{"launches",
          "the earlier CUDA port's sizes are bound by launches: device operations and host submissions a frame, "
          "each GPU broad phase with and without CUDA graphs (broad phase alone, 24 triangles)",
          0.3,
          {},
          {},
          {}};
  bool any = false;
  for (std::size_t n : {1024u, 2048u, 4096u})
    for (const auto& b : broad_strategies())
      if (b.device == Device::Gpu) {
        any = true;
        for (bool graphs : {true, false}) {
          PipelineConfig c = pair_of(b.name, "");
          c.options.graphs = graphs;
          add(s, {brownian(n, 24, Speed::Slow, 24), c});
        }
      }
  if (!any) s.skipped.push_back("launches: no GPU strategy in this build");
  return s;
}

Suite scaling() {
  Suite s{"scaling", "N from 1K to 4M objects of 24 triangles, and T from 8 to 12K triangles at 1024 objects",
          0.3,       {},
          {},        {}};
  // The CPU rows at 64K to 256K objects take minutes (linked-list's first frame alone, tens of
  // seconds): results/cpu/scaling.json has them from a run on a CPU machine.
  s.cpu_object_cap = 1u << 14;
  for (std::size_t n = 1024; n <= (4u << 20); n *= 4)
    for (const auto& b : broad_strategies()) {
      if (b.peer) continue;  // the peers suite measures them
      add(s, {brownian(n, 24, Speed::Slow, frames_for(n)), pair_of(b.name, "obb-tree")});
      // The broad phase alone too, where the narrow phase would hide it.
      add(s, {brownian(n, 24, Speed::Slow, frames_for(n)), pair_of(b.name, "")});
    }
  for (std::size_t n = 1024; n <= (4u << 20); n *= 4)
    for (const std::string& narrow : gpu_narrow_names())
      add(s, {brownian(n, 24, Speed::Slow, frames_for(n)), pair_of("gpu-cell-sweep", narrow)});
  // gpu-cell-sweep's three sweeps, the broad phase alone, beside auto's row above: where each
  // stops paying, which places auto's switches (GpuCellSweep::sweep_threads).
  for (std::size_t n = 1024; n <= (1u << 20); n *= 4)
    for (int threads : {1, 5, 32}) {
      PipelineConfig sweep = pair_of("gpu-cell-sweep", "");
      sweep.options.values["sweep-threads"] = std::to_string(threads);
      add(s, {brownian(n, 24, Speed::Slow, frames_for(n)), sweep});
    }
  if (device_available(Device::Gpu))
    for (uint32_t n = 1024; n <= (4u << 20); n *= 4) s.sort_references.push_back(n);
  for (std::size_t t : {8u, 24u, 96u, 384u, 1536u, 6144u, 12288u})
    for (const auto& n : narrow_strategies())
      if (!n.peer) add(s, {brownian(1024, t, Speed::Slow, 12), pair_of("sort-sweep", n.name)});
  return s;
}

Suite narrow() {
  Suite s{"narrow",
          "GPU narrow phases against the CPU's: the earlier CUDA port's largest case (4096 x 24), 1M objects of 24 "
          "triangles, and T from 8 to 12K triangles at 1024 objects; candidates handed over on the device",
          0.3,
          {},
          {},
          {}};
  const auto gpu = gpu_narrow_names();
  if (gpu.empty()) s.skipped.push_back("narrow: no GPU strategy in this build");
  const bool all_triangles = std::find(gpu.begin(), gpu.end(), "gpu-all-triangles") != gpu.end();
  const BrownianOptions seed_largest = brownian(4096, 24, Speed::Slow, 24);
  for (const char* broad : {"gpu-cell-sweep", "gpu-radix", "gpu-brute"})
    for (const std::string& n : gpu) add(s, {seed_largest, pair_of(broad, n)});
  for (const std::string& n : gpu) {
    // What chaining the phases on the device saves (a host wait a frame), and what float saves.
    PipelineConfig unchained = pair_of("gpu-cell-sweep", n);
    unchained.options.chain_phases = false;
    add(s, {seed_largest, unchained});
    PipelineConfig in_float = pair_of("gpu-cell-sweep", n);
    in_float.options.precision = Precision::Float;
    add(s, {seed_largest, in_float});
  }
  add(s, {seed_largest, pair_of("linked-list", "obb-tree")});  // the CPU baseline
  const BrownianOptions million = brownian(1u << 20, 24, Speed::Slow, frames_for(1u << 20));
  for (const std::string& n : gpu) add(s, {million, pair_of("gpu-cell-sweep", n)});
  // The replayed frames staged each in its own time, beside those whose next frame's poses go up
  // while this one is detected (the default rows) and the bare upload of as many poses (the bus):
  // what uploading ahead hides.
  for (const BrownianOptions& scene : {seed_largest, million})
    for (const std::string& n : gpu)
      if (n == "gpu-all-triangles") {
        PipelineConfig staged = pair_of("gpu-cell-sweep", n);
        staged.options.upload_ahead = false;
        add(s, {scene, staged});
        // The poses sent as what they are (a quaternion, a translation and a scale), in double and in
        // float: the replay held in that form and uploaded ahead, and staged frame by frame; what a
        // smaller pose saves of the bus beside the affine rows, and what rounding it costs against
        // the oracle.
        for (PoseUpload form : {PoseUpload::Rigid, PoseUpload::RigidFloat})
          for (bool ahead : {true, false}) {
            PipelineConfig rigid = pair_of("gpu-cell-sweep", n);
            rigid.options.pose_upload = form;
            rigid.options.upload_ahead = ahead;
            BenchCase c{scene, rigid};
            c.count_errors = true;
            add(s, c);
          }
      }
  s.upload_references = {4096, 1u << 20};
  // The same scenes with the motion on the device: what the poses' staging and upload cost.
  for (const BrownianOptions& scene : {seed_largest, million})
    for (const std::string& n : gpu)
      if (find_narrow(n).takes.queued) {  // the motion on the device needs the phases chained
        BenchCase c{scene, pair_of("gpu-cell-sweep", n)};
        c.device_motion = true;
        add(s, c);
      }
  // gpu-all-triangles' layouts side by side at the sizes where auto picks spread (a warp a pair)
  // and pooled (a warp dealing out 32 pairs' work): what each costs where the other is picked, and
  // what listing the overlapping triangle pairs costs or saves; each layout compiled capped as
  // well also uncapped and capped (twice the resident warps against the spills).
  if (all_triangles) {
    const NarrowStrategy& at = find_narrow("gpu-all-triangles");
    const Policy capped = at.policy()["compiled_capped"];
    const auto takes_cap = [&](const std::string& layout) {
      return std::find(capped.begin(), capped.end(), layout) != capped.end();
    };
    for (const BrownianOptions& scene : {seed_largest, million})
      for (const std::string& layout : option_choices(at, "triangle-layout")) {
        if (layout == "auto") continue;
        BenchCase c{scene, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
        c.config.options.values["triangle-layout"] = layout;
        c.device_motion = true;
        if (!takes_cap(layout)) {
          add(s, c);
          continue;
        }
        for (const std::string& cap : option_choices(at, "register-cap")) {
          if (cap == "auto") continue;
          c.config.options.values["register-cap"] = cap;
          add(s, c);
        }
      }
  }
  // Between the two, at 64K objects (where auto picks spread and the GPU peers come closest): the
  // frame from resident poses with auto, spread and pooled, to place auto's switch.
  if (all_triangles) {
    const BrownianOptions between = brownian(1u << 16, 24, Speed::Slow, frames_for(1u << 16));
    for (const char* layout : {"auto", "spread", "pooled"}) {
      BenchCase c{between, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
      if (std::string(layout) != "auto") c.config.options.values["triangle-layout"] = layout;
      c.device_motion = true;
      c.time_motion = false;
      add(s, c);
    }
  }
  // What float saves at 1M objects, where the narrow phase is most of the frame; and there what
  // the pooled layout's cap does in float, whose kernel needs fewer registers.
  if (all_triangles)
    for (const char* cap : {"auto", "0"}) {
      BenchCase c{million, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
      c.config.options.precision = Precision::Float;
      c.config.options.values["register-cap"] = cap;
      c.device_motion = true;
      add(s, c);
    }
  // The frame the targets name, with the step out of its time (motion:resident): the boxes, broad
  // and narrow phases and the pairs' return, from poses already on the device.
  if (all_triangles)
    for (const BrownianOptions& scene : {seed_largest, million})
      for (Precision p : {Precision::Double, Precision::Float}) {
        BenchCase c{scene, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
        c.config.options.precision = p;
        c.device_motion = true;
        c.time_motion = false;
        add(s, c);
      }
  // Moller's interval test beside the default SAT (docs/decisions/moller-not-default.md).
  if (all_triangles)
    for (const BrownianOptions& scene : {seed_largest, million})
      for (Precision p : {Precision::Double, Precision::Float}) {
        BenchCase c{scene, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
        c.config.options.triangle_test = TriTest::Moller;
        c.config.options.precision = p;
        c.device_motion = true;
        add(s, c);
      }
  // gpu-cell-sweep's thread per object, thread per object and column, and warp per object, beside
  // auto's choice, same scenes and pair; and at the earlier CUDA port's size the frame in one block (--one-block),
  // the comparison.
  for (const BrownianOptions& scene : {seed_largest, million})
    for (int threads : {1, 5, 32}) {
      BenchCase c{scene, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
      c.config.options.values["sweep-threads"] = std::to_string(threads);
      c.device_motion = true;
      add(s, c);
    }
  {
    BenchCase c{seed_largest, pair_of("gpu-cell-sweep", "gpu-all-triangles")};
    c.config.options.values["one-block"] = "on";
    c.device_motion = true;
    add(s, c);
  }
  for (std::size_t t : {8u, 24u, 96u, 384u, 1536u, 6144u, 12288u}) {
    add(s, {brownian(1024, t, Speed::Slow, 12), pair_of("gpu-cell-sweep", "obb-tree")});
    for (const std::string& n : gpu) add(s, {brownian(1024, t, Speed::Slow, 12), pair_of("gpu-cell-sweep", n)});
  }
  return s;
}

Suite accuracy() {
  Suite s{"accuracy",
          "speed against accuracy: every narrow phase in every precision it has (float and double; the "
          "conservative, filtered and exact modes of every narrow phase of ours; the peers in "
          "double), on scenes at the extremes of floating point; false negatives and positives against "
          "the oracle",
          0.02,
          {},
          {},
          {}};
  for (const ExtremeScene& e : extreme_scenes())
    for (const auto& n : narrow_strategies())
      for (Precision p : n.precisions) {
        BenchCase c{{}, pair_of(kReferenceBroad, n.name)};
        c.config.options.precision = p;
        c.extreme = e.name;
        add(s, c);
        // The same arithmetic in world coordinates: what computing in one object's frame buys.
        if (n.world_frame && (p == Precision::Float || p == Precision::Double)) {
          c.config.options.frame = Frame::World;
          add(s, c);
        }
      }
  return s;
}

// The libraries users would pick instead, beside our CPU baseline and our best CPU and GPU
// pipelines, on the earlier CUDA port's scenes, larger N and larger meshes; every case counts its errors
// against the oracle's answers.
Suite peers() {
  Suite s{"peers",
          "FCL, Bullet, NVIDIA Warp and Newton beside our CPU baseline and best CPU and GPU pipelines: the "
          "earlier CUDA port's scenes, N to 256K (1M on the GPU), T to 6144; false negatives and positives against the "
          "exact oracle",
          0.3,
          {},
          {},
          {}};
  std::vector<PipelineConfig> ours = {pair_of("linked-list", "obb-tree"), pair_of("cell-sweep", "obb-tree"),
                                      pair_of("gpu-cell-sweep", "gpu-warp"),
                                      pair_of("gpu-cell-sweep", "gpu-all-triangles"), pair_of("gpu-brute", "gpu-warp")};
  std::vector<PipelineConfig> theirs;
  for (const auto& n : narrow_strategies())
    if (n.peer) theirs.push_back(pair_of(n.name == "fcl-obb" ? "fcl" : n.name, n.name));
  if (theirs.empty()) s.skipped.push_back("peers: neither FCL nor Bullet was found when this build was configured");
  auto add_scene = [&](const BrownianOptions& scene) {
    for (const auto* list : {&ours, &theirs})
      for (const PipelineConfig& config : *list) {
        if (registered(config.broad, true) && find_broad(config.broad).device == Device::Gpu &&
            !device_available(Device::Gpu)) {
          s.skipped.push_back("peers: " + config.broad + " + " + config.narrow + ": no GPU here");
          continue;
        }
        BenchCase c{scene, config};
        c.count_errors = true;
        add(s, c);
        // Our GPU pipelines also from poses resident on the device, as the GPU peers are timed.
        if (list == &ours && registered(config.broad, true) && find_broad(config.broad).device == Device::Gpu) {
          c.count_errors = false;
          c.device_motion = true;
          c.time_motion = false;
          add(s, c);
        }
      }
    for (const PythonPeer& peer : python_peers())
      for (Precision precision : peer.precisions) {
        BenchCase c{scene, pair_of(peer.name, peer.name)};
        c.config.options.precision = precision;
        c.count_errors = true;
        add_python_peer(s, c, peer);
      }
  };
  for (std::size_t n : {1024u, 2048u, 4096u})
    for (std::size_t t : {8u, 24u}) add_scene(brownian(n, t, Speed::Slow, 24));
  // 1M: the GPU pipelines and GPU peers (the CPU's stop at 256K, skipped with the reason).
  for (std::size_t n : {16384u, 65536u, 262144u, 1u << 20}) add_scene(brownian(n, 24, Speed::Slow, frames_for(n)));
  for (std::size_t t : {96u, 384u, 1536u, 6144u}) add_scene(brownian(1024, t, Speed::Slow, 12));
  return s;
}

// The Brownian scene with one large fixed object under it: a cube whose top face is a floor below
// every object (none touches it) and whose box holds them all, as a container or a room would.
SceneDescription container_scene(std::size_t objects, std::size_t frames) {
  SceneDescription scene = make_brownian(brownian(objects, 24, Speed::Slow, frames));
  const double side = scene.walls->hi[0] - scene.walls->lo[0], half = 2 * side;
  scene.mesh_specs.push_back({{"generator", "cube"}, {"half_side", half}});
  scene.meshes.push_back(make_cube(half));
  ObjectState floor;
  floor.mesh = uint32_t(scene.meshes.size() - 1);
  floor.fixed = true;
  floor.position = {scene.walls->lo[0] + side / 2, scene.walls->lo[1] - half - 1.5, scene.walls->lo[2] + side / 2};
  scene.objects.push_back(floor);
  return scene;
}

// Every scene family at 64K and 1M objects (big meshes at their own sizes): the GPU broad phases
// with the narrow phase that suits the meshes, the CPU's best pipeline at 64K, every replayed case
// checked against the oracle, and the GPU pipelines also from poses resident on the device.
Suite scenes() {
  Suite s{"scenes",
          "the scene families users have (mixed sizes, a terrain, a pile, clusters, a container, big meshes) beside "
          "the uniform Brownian scene: GPU broad phases, the best GPU and CPU pipelines, FCL and Bullet at 64K, the "
          "GPU peers on mixed sizes, the terrain and big meshes, errors against the oracle",
          0.2,
          {},
          {},
          {}};
  s.cpu_object_cap = (1u << 16) + 1;  // the ground and the container: 64K objects and one more
  using Source = std::function<std::shared_ptr<const SceneDescription>()>;
  const auto shared = [](auto make) -> Source {
    return [make] { return std::make_shared<const SceneDescription>(make()); };
  };
  for (std::size_t n : {std::size_t(1) << 16, std::size_t(1) << 20}) {
    const bool large = n >= (1u << 20);
    const std::size_t frames = frames_for(n);
    // The GPU broad phases with `narrow`; the CPU's best at 64K; with `in_grid`, the cell sweep's
    // grid as wide as the largest box too, and at 64K gpu-lbvh walking it with the rest, for
    // comparison where one box outgrows the rest (at 1M such a walk takes about a second a frame).
    const auto pairs_with = [&](const std::vector<std::string>& narrows, bool in_grid) {
      std::vector<PipelineConfig> out;
      for (const std::string& narrow : narrows)
        for (const auto& b : broad_strategies())
          if (!b.peer && b.device == Device::Gpu) out.push_back(pair_of(b.name, narrow));
      for (const char* broad : {"gpu-cell-sweep", "gpu-lbvh"}) {
        if (!in_grid || (large && std::string(broad) == "gpu-lbvh")) continue;
        PipelineConfig c = pair_of(broad, narrows.front());
        c.options.values["large-boxes"] = "in-grid";
        out.push_back(c);
      }
      if (!large) {
        out.push_back(pair_of("cell-sweep", "obb-tree"));
        // The CPU peers this build has, beside the CPU's best, on one thread as they come.
        for (const auto& peer : narrow_strategies())
          if (peer.peer) out.push_back(pair_of(peer.name == "fcl-obb" ? "fcl" : peer.name, peer.name));
      }
      return out;
    };
    const std::vector<PipelineConfig> pairs = pairs_with({"gpu-all-triangles"}, false);
    // A terrain of many triangles under small objects: the tree walks (all-triangles is O(T^2) a pair).
    std::vector<PipelineConfig> terrain_pairs = pairs_with({"gpu-warp"}, true);
    terrain_pairs.push_back(pair_of("gpu-cell-sweep", "gpu-dfs"));
    // The objects' own pairs walked too, as the terrain's (gpu-warp decides pairs of two small meshes
    // by every triangle pair): what that saves.
    PipelineConfig walked = pair_of("gpu-cell-sweep", "gpu-warp");
    walked.options.values["small-meshes"] = "walk";
    terrain_pairs.push_back(walked);
    const std::vector<PipelineConfig> with_in_grid = pairs_with({"gpu-all-triangles"}, true);
    // Beside each slow family, the uniform Brownian scene of its amount of work (its candidate pairs
    // an object), with the default GPU pipeline and at 64K the CPU's best: the yardstick of the
    // family's frame.
    std::vector<PipelineConfig> yardstick{pair_of("gpu-cell-sweep", "gpu-all-triangles")};
    if (!large) yardstick.push_back(pair_of("cell-sweep", "obb-tree"));
    const auto add_uniform_like = [&](const std::string& family, std::function<SceneDescription()> make) {
      add_scene_cases(s, {shared([=] { return uniform_like(make(), n, frames); }), "uniform-like-" + family, n, 24, 24},
                      yardstick, true);
    };
    for (Speed speed : {Speed::Slow, Speed::Fast}) {
      if (speed == Speed::Fast && large) continue;  // fast motion at 64K: the coherence it breaks shows there
      const std::string suffix = speed == Speed::Fast ? "-fast" : "";
      const bool slow = speed == Speed::Slow;
      add_scene_cases(s,
                      {shared([=] { return make_brownian(brownian(n, 24, speed, frames)); }),
                       "brownian-" + speed_name(speed), n, 24, 24},
                      pairs, true);
      MixedSizesOptions mixed;
      mixed.objects = n;
      mixed.speed = speed;
      mixed.frames = frames;
      const SceneCases mixed_cases{shared([=] { return make_mixed_sizes(mixed); }), "mixed-sizes" + suffix, n, 24, 24};
      add_scene_cases(s, mixed_cases, pairs, true);
      // The GPU peers on the families users bring, at 64K (a scene of many meshes travels to them
      // as text, one mesh an object).
      if (slow && !large) add_scene_peers(s, mixed_cases);
      if (slow) add_uniform_like("mixed-sizes", [=] { return make_mixed_sizes(mixed); });
      GroundOptions ground;
      ground.objects = n;
      ground.terrain_triangles = large ? 200000 : 20000;
      ground.speed = speed;
      ground.frames = frames;
      const SceneCases ground_cases{shared([=] { return make_ground(ground); }), "ground" + suffix, n + 1, 24,
                                    ground.terrain_triangles};
      add_scene_cases(s, ground_cases, terrain_pairs, true);
      if (slow && !large) add_scene_peers(s, ground_cases);
      if (slow) add_uniform_like("ground", [=] { return make_ground(ground); });
      ClustersOptions clusters;
      clusters.objects = n;
      clusters.speed = speed;
      clusters.frames = frames;
      add_scene_cases(s, {shared([=] { return make_clusters(clusters); }), "clusters" + suffix, n, 24, 24}, pairs,
                      true);
      if (slow) add_uniform_like("clusters", [=] { return make_clusters(clusters); });
      PileOptions pile;
      pile.objects = n;
      pile.speed = speed;
      pile.frames = frames;
      add_scene_cases(s, {shared([=] { return make_pile(pile); }), "pile" + suffix, n, 24, 24}, pairs, true);
      if (slow) add_uniform_like("pile", [=] { return make_pile(pile); });
    }
    add_scene_cases(s, {shared([=] { return container_scene(n, frames); }), "container", n + 1, 24, 24}, with_in_grid,
                    true);
    // The container's box meets every other: its yardstick has as many candidates an object.
    add_uniform_like("container", [=] { return container_scene(n, frames); });
  }
  // Big meshes: two linked tori of a million triangles each, and sixteen blobs of 100,000, with
  // the tree walks (all-triangles is O(T^2) a pair).
  std::vector<PipelineConfig> walks;
  for (const char* narrow : {"gpu-dfs", "gpu-warp", "gpu-bfs"}) walks.push_back(pair_of("gpu-cell-sweep", narrow));
  walks.push_back(pair_of("cell-sweep", "obb-tree"));
  for (const auto& [objects, triangles, shape, label] :
       {std::tuple{std::size_t(2), std::size_t(1000000), BigShape::Torus, "big-tori"},
        std::tuple{std::size_t(16), std::size_t(100000), BigShape::Blob, "big-blobs"}}) {
    BigMeshesOptions big;
    big.objects = objects;
    big.triangles = triangles;
    big.shape = shape;
    big.frames = 24;
    const SceneCases big_cases{shared([=] { return make_big_meshes(big); }), label, objects, triangles, triangles};
    add_scene_cases(s, big_cases, walks, true);
    add_scene_peers(s, big_cases);
  }
  return s;
}

// Each simplification a scene allows, on and off, with its errors against the oracle: --static on
// the ground family with 90% of its objects resting, fixed, on the terrain (pairs of two unmoved
// objects keep their answers, their boxes are kept), at 64K and 1M objects, and on the pile at 64K
// (its floor fixed, its objects moving): the pipeline's cache where the candidates come to the host
// (CPU phases, or a GPU broad phase before a CPU narrow one), the GPU narrow phase's own where they
// stay on the device. Spheres as spheres, CPU and GPU, beside their 24-triangle meshes; boxes as
// boxes beside their 12 triangles; capsules as capsules beside their 48 triangles; convex
// polytopes of 24 to 100 faces as polytopes beside their triangles (on the GPU, boxes and
// polytopes by gpu-spheres' polytope test). And meshes that declare no shape, modelled on request
// (--model): sphere meshes of 24 and 200 triangles under tolerance=0.05 and 0.3, cube meshes under
// auto, beside the meshes unmodelled; the oracle decides the meshes, so a tolerance's errors are its cost.
Suite model() {
  Suite s{"model",
          "what a scene lets the pipeline leave out, on and off: --static on a terrain with 90% of its objects at "
          "rest and on a pile; analytic spheres, boxes, capsules and convex polytopes as themselves and as their "
          "meshes; sphere and cube meshes modelled by --model tolerance=EPS and auto; 64K and 1M objects; errors "
          "against the oracle on the meshes",
          0.2,
          {},
          {},
          {}};
  s.cpu_object_cap = (1u << 16) + 1;
  using Source = std::function<std::shared_ptr<const SceneDescription>()>;
  for (std::size_t n : {std::size_t(1) << 16, std::size_t(1) << 20}) {
    GroundOptions ground;
    ground.objects = n;
    ground.terrain_triangles = n >= (1u << 20) ? 200000 : 20000;
    ground.resting = 0.9;
    ground.gap = 0;
    ground.resting_fixed = true;
    ground.frames = frames_for(n);
    const Source source = [ground] { return std::make_shared<const SceneDescription>(make_ground(ground)); };
    // Each pair with --static on and off: the CPU's, the GPU broad phase's candidates on the host
    // (where the pipeline's cache keeps the answers), and a GPU narrow phase chained on the device.
    const auto static_on_and_off = [](const char* gpu_narrow) {
      std::vector<PipelineConfig> pairs;
      for (const auto& [broad, narrow] : {std::pair{"cell-sweep", "obb-tree"}, std::pair{"gpu-cell-sweep", "obb-tree"},
                                          std::pair{"gpu-cell-sweep", gpu_narrow}})
        for (bool keep : {true, false}) {
          PipelineConfig c = pair_of(broad, narrow);
          c.options.keep_unmoved = keep;
          pairs.push_back(c);
        }
      return pairs;
    };
    add_scene_cases(s, {source, "ground-resting", n + 1, 24, ground.terrain_triangles}, static_on_and_off("gpu-warp"),
                    true);
    // The pile at 64K (as the scenes suite names it: its objects, its floor's tiles on top): the
    // tiles never move, the objects press on each other every frame; with its small meshes the GPU
    // narrow phase is the scenes suite's, gpu-all-triangles.
    if (n == (std::size_t(1) << 16)) {
      PileOptions pile;
      pile.objects = n;
      pile.frames = frames_for(n);
      const Source pile_source = [pile] { return std::make_shared<const SceneDescription>(make_pile(pile)); };
      add_scene_cases(s, {pile_source, "pile", n, 24, 24}, static_on_and_off("gpu-all-triangles"), true);
    }
    // Spheres as spheres: the Brownian scene's 24-triangle spheres declared analytic, decided as
    // spheres (`spheres`) and as their meshes (`obb-tree`, the oracle's answer): the rows' errors
    // are what the tessellation misses of the true spheres.
    BrownianOptions spheres = brownian(n, 24, Speed::Slow, frames_for(n));
    spheres.analytic_spheres = true;
    const Source sphere_source = [spheres] { return std::make_shared<const SceneDescription>(make_brownian(spheres)); };
    // `shapes` too: what --narrow auto picks for declared spheres on the CPU.
    add_scene_cases(s, {sphere_source, "brownian-analytic-spheres", n, 24, 24},
                    {pair_of("cell-sweep", "spheres"), pair_of("cell-sweep", "shapes"),
                     pair_of("cell-sweep", "obb-tree"), pair_of("gpu-cell-sweep", "gpu-spheres"),
                     pair_of("gpu-cell-sweep", "gpu-all-triangles"), pair_of("gpu-cell-sweep", "gpu-warp")},
                    true);
    // Sphere meshes that declare no shape, modelled on request: --model tolerance=EPS takes a mesh
    // within EPS of its bounding sphere as that sphere (a 24-triangle sphere is 0.25 from it, a
    // 200-triangle one 0.045: at 0.05 the coarser stays a mesh), decided as spheres, beside the
    // meshes unmodelled. The oracle decides the meshes: a modelled row's errors are the tolerance's cost.
    for (std::size_t triangles : {std::size_t(24), std::size_t(200)}) {
      const BrownianOptions meshes = brownian(n, triangles, Speed::Slow, frames_for(n));
      SceneCases mesh_cases{[meshes] { return std::make_shared<const SceneDescription>(make_brownian(meshes)); },
                            "brownian-sphere-meshes", n, triangles, triangles};
      add_scene_cases(s, mesh_cases,
                      {pair_of("cell-sweep", "obb-tree"), pair_of("gpu-cell-sweep", "gpu-all-triangles")}, true);
      for (double tolerance : {0.05, 0.3}) {
        mesh_cases.model = {true, tolerance};
        add_scene_cases(s, mesh_cases,
                        {pair_of("cell-sweep", "spheres"), pair_of("cell-sweep", "shapes"),
                         pair_of("gpu-cell-sweep", "gpu-spheres")},
                        true);
      }
    }
    // Mixed sizes (spheres, cubes and tori over two decades of size) modelled: auto takes the cubes
    // as boxes, tolerance=0.3 the 24-triangle spheres as spheres too; the tori stay meshes. With
    // sizes this far apart a small object just inside a large sphere's chords can meet the mesh and
    // not the sphere: the misses a tolerance can cost, beside its extra contacts.
    MixedSizesOptions mixed;
    mixed.objects = n;
    mixed.frames = frames_for(n);
    SceneCases mixed_cases{[mixed] { return std::make_shared<const SceneDescription>(make_mixed_sizes(mixed)); },
                           "mixed-sizes", n, 24, 24};
    add_scene_cases(s, mixed_cases, {pair_of("cell-sweep", "obb-tree"), pair_of("gpu-cell-sweep", "gpu-all-triangles")},
                    true);
    for (const ModelChoice model : {ModelChoice{true, 0}, ModelChoice{true, 0.3}}) {
      mixed_cases.model = model;
      add_scene_cases(s, mixed_cases, {pair_of("cell-sweep", "shapes"), pair_of("gpu-cell-sweep", "gpu-spheres")},
                      true);
    }
    // Boxes as boxes: unit cubes declared analytic boxes, decided as boxes (`shapes`) and as their
    // 12 triangles (`obb-tree`, the oracle's answer, which for a box is the box's exactly).
    BrownianOptions boxes = brownian(n, 12, Speed::Slow, frames_for(n));
    boxes.mesh_spec = nlohmann::json{{"generator", "cube"}, {"half_side", 1.0}, {"shape", "box"}};
    const Source box_source = [boxes] { return std::make_shared<const SceneDescription>(make_brownian(boxes)); };
    add_scene_cases(s, {box_source, "brownian-analytic-boxes", n, 12, 12},
                    {pair_of("cell-sweep", "shapes"), pair_of("cell-sweep", "obb-tree"),
                     pair_of("gpu-cell-sweep", "gpu-spheres"), pair_of("gpu-cell-sweep", "gpu-warp"),
                     pair_of("gpu-cell-sweep", "gpu-all-triangles")},
                    true);
    // Cube meshes that declare no shape: --model auto takes each as the box its triangles tile,
    // decided as a box, beside its 12 triangles unmodelled (the same answers: the box is its mesh).
    BrownianOptions cubes = boxes;
    cubes.mesh_spec = nlohmann::json{{"generator", "cube"}, {"half_side", 1.0}};
    SceneCases cube_cases{[cubes] { return std::make_shared<const SceneDescription>(make_brownian(cubes)); },
                          "brownian-cube-meshes", n, 12, 12};
    add_scene_cases(s, cube_cases, {pair_of("cell-sweep", "obb-tree"), pair_of("gpu-cell-sweep", "gpu-all-triangles")},
                    true);
    cube_cases.model = {true, 0};
    add_scene_cases(s, cube_cases, {pair_of("cell-sweep", "shapes"), pair_of("gpu-cell-sweep", "gpu-spheres")}, true);
    // Capsules as capsules: 48-triangle capsules (the cylinder as long as the radius) declared
    // analytic, decided as capsules (`shapes`) and as their meshes (`obb-tree`, the oracle's answer):
    // the rows' errors are what the tessellation misses of the true capsules.
    BrownianOptions capsules = brownian(n, 48, Speed::Slow, frames_for(n));
    capsules.mesh_spec = nlohmann::json{
        {"generator", "capsule"}, {"triangles", 48}, {"radius", 0.5}, {"half_length", 0.5}, {"shape", "capsule"}};
    const Source capsule_source = [capsules] {
      return std::make_shared<const SceneDescription>(make_brownian(capsules));
    };
    add_scene_cases(s, {capsule_source, "brownian-analytic-capsules", n, 48, 48},
                    {pair_of("cell-sweep", "shapes"), pair_of("cell-sweep", "obb-tree"),
                     pair_of("gpu-cell-sweep", "gpu-spheres"), pair_of("gpu-cell-sweep", "gpu-warp"),
                     pair_of("gpu-cell-sweep", "gpu-all-triangles")},
                    true);
    // Convex polytopes as polytopes: random hulls of 24, 48, 76 and 100 faces, a quarter of the
    // objects each, declared convex, decided as polytopes (`shapes`) and as their triangles
    // (`obb-tree`, the oracle's answer, which for a polytope is the polytope's exactly).
    const BrownianOptions convex = brownian(n, 62, Speed::Slow, frames_for(n));
    const Source convex_source = [convex] {
      SceneDescription scene = make_brownian(convex);
      scene.mesh_specs.clear();
      scene.meshes.clear();
      for (const int faces : {24, 48, 76, 100}) {
        scene.mesh_specs.push_back(
            {{"generator", "polytope"}, {"triangles", faces}, {"seed", faces}, {"shape", "convex"}});
        scene.meshes.push_back(mesh_from_spec(scene.mesh_specs.back(), "model suite", ""));
      }
      for (std::size_t i = 0; i < scene.objects.size(); ++i) scene.objects[i].mesh = uint32_t(i % 4);
      return std::make_shared<const SceneDescription>(std::move(scene));
    };
    // gpu-spheres with every polytope decided as one, beside its default (boxes alone; the rest walked).
    PipelineConfig every_polytope = pair_of("gpu-cell-sweep", "gpu-spheres");
    every_polytope.options.values["polytopes"] = "all";
    add_scene_cases(s, {convex_source, "brownian-analytic-convex", n, 62, 100},
                    {pair_of("cell-sweep", "shapes"), pair_of("cell-sweep", "obb-tree"),
                     pair_of("gpu-cell-sweep", "gpu-spheres"), every_polytope, pair_of("gpu-cell-sweep", "gpu-warp"),
                     pair_of("gpu-cell-sweep", "gpu-all-triangles")},
                    true);
  }
  return s;
}

// The CPU pipeline on one thread and on every hardware thread (--threads, default 0: all), its broad
// phases alone too, beside FCL and Bullet, which run on one thread as they come: Brownian scenes of
// 64K and 256K objects of 24 triangles. The rows' `cpu_threads` counter says how many each ran on.
Suite threads() {
  Suite s{"threads",
          "the CPU pipeline on one thread and on every hardware thread (cell-sweep + obb-tree, and the broad "
          "phases alone), beside FCL and Bullet (one thread): 64K and 256K objects of 24 triangles",
          0.2,
          {},
          {},
          {}};
  for (std::size_t n : {std::size_t(1) << 16, std::size_t(1) << 18}) {
    const BrownianOptions scene = brownian(n, 24, Speed::Slow, frames_for(n));
    for (const char* threads : {"1", "0"})
      for (const auto& [broad, narrow] :
           {std::pair{"cell-sweep", "obb-tree"}, std::pair{"cell-sweep", ""}, std::pair{"sort-sweep", ""}}) {
        PipelineConfig c = pair_of(broad, narrow);
        c.options.values[threads_option().name] = threads;
        add(s, {scene, c});
      }
    for (const auto& n : narrow_strategies())
      if (n.peer) add(s, {scene, pair_of(n.name == "fcl-obb" ? "fcl" : n.name, n.name)});
  }
  return s;
}

const std::vector<std::pair<std::string, std::function<Suite()>>>& table() {
  static const std::vector<std::pair<std::string, std::function<Suite()>>> t = {
      {"quick", quick},       {"cuda-port", cuda_port}, {"movement", movement}, {"blocksize", blocksize},
      {"launches", launches}, {"narrow", narrow},       {"scaling", scaling},   {"accuracy", accuracy},
      {"peers", peers},       {"scenes", scenes},       {"model", model},       {"threads", threads}};
  return t;
}

}  // namespace

std::size_t BenchCase::objects() const {
  if (labelled_scene()) return scene_objects;
  if (!extreme.empty()) return find_extreme_scene(extreme).replay.geometry.object_count();
  return scene.objects;
}

std::size_t BenchCase::largest_mesh() const {
  if (labelled_scene()) return scene_largest_mesh;
  std::size_t most = 0;
  if (!extreme.empty())
    for (const Mesh& m : find_extreme_scene(extreme).replay.geometry.meshes) most = std::max(most, m.size());
  else most = scene.triangles;
  return most;
}

std::size_t BenchCase::triangles() const {
  if (labelled_scene()) return scene_triangles;
  if (!extreme.empty()) {
    const Replay& r = find_extreme_scene(extreme).replay;
    return r.geometry.meshes[0].size() + r.geometry.meshes[1].size();
  }
  return scene.triangles;
}

std::string BenchCase::scene_part() const {
  const std::string label = labelled_scene()   ? scene_label
                            : !extreme.empty() ? extreme
                                               : "brownian-" + speed_name(scene.speed);
  return "scene:" + label + "/N:" + std::to_string(objects()) + "/T:" + std::to_string(triangles());
}

std::string BenchCase::name(const std::string& suite) const {
  if (!python_peer.empty())
    return suite + "/" + scene_part() + "/broad:" + python_peer + "/narrow:" + python_peer +
           "/precision:" + std::string(to_string(config.options.precision));
  std::string name = suite + "/" + scene_part() + "/broad:" + config.broad +
                     "/narrow:" + (config.narrow.empty() ? "none" : config.narrow) +
                     "/precision:" + std::string(to_string(config.options.precision));
  if (config.options.bounds == BoundsKind::Tight) name += "/bounds:tight";
  if (config.options.frame == Frame::World) name += "/frame:world";
  if (config.options.triangle_test == TriTest::Moller) name += "/tri-test:moller";
  if (!config.options.keep_unmoved) name += "/static:off";
  if (model.enabled) name += "/model:" + to_string(model);
  // Each strategy option whose value is not its default, under its case key: the narrow phase's
  // before the GPU settings, the broad phase's after them, as the names always read. An option both
  // phases declare (--threads) is named once, where it first comes.
  std::vector<std::string> named;
  const auto own_options = [&](const OptionSchema& schema) {
    std::string part;
    for (const OptionSpec& spec : schema) {
      const auto it = config.options.values.find(spec.name);
      if (it == config.options.values.end() || it->second == spec.default_value) continue;
      if (std::find(named.begin(), named.end(), spec.name) != named.end()) continue;
      named.push_back(spec.name);
      part += "/" + spec.key() + ":" + it->second;
    }
    return part;
  };
  if (!config.narrow.empty()) name += own_options(find_narrow(config.narrow).options);
  const BroadStrategy& broad = find_broad(config.broad);
  if (broad.device == Device::Gpu)
    name += "/block:" + std::to_string(config.options.block_size) + (config.options.graphs ? "" : "/graphs:off") +
            (config.options.chain_phases ? "" : "/chain:off") +
            (device_motion ? (time_motion ? "/motion:device" : "/motion:resident") : "");
  // How host poses reach a GPU phase, where not the default (affine, uploaded ahead): a rigid form,
  // staged frame by frame.
  if (uploads_in_form()) name += "/pose-upload:" + std::string(to_string(config.options.pose_upload));
  if (gpu_takes_host_poses() && !config.options.upload_ahead) name += "/upload-ahead:off";
  name += own_options(broad.options);
  return name;
}

bool BenchCase::gpu_takes_host_poses() const {
  if (device_motion || !python_peer.empty()) return false;
  return find_broad(config.broad).device == Device::Gpu ||
         (!config.narrow.empty() && find_narrow(config.narrow).device == Device::Gpu);
}

bool BenchCase::uploads_in_form() const {
  return config.options.pose_upload != PoseUpload::Affine && gpu_takes_host_poses();
}

nlohmann::json BenchCase::params(const std::string& suite) const {
  nlohmann::json p{{"suite", suite},
                   {"broad", config.broad},
                   {"narrow", config.narrow.empty() ? "none" : config.narrow},
                   {"precision", std::string(to_string(config.options.precision))},
                   {"motion", device_motion ? (time_motion ? "device" : "resident") : "replay"},
                   {"bounds", config.options.bounds == BoundsKind::Tight ? "tight" : "cube"},
                   {"tri-test", config.options.triangle_test == TriTest::Moller ? "moller" : "sat"},
                   {"frame", config.options.frame == Frame::World ? "world" : "object"}};
  // Only where off, so that default rows keep their params. Rows from before the switch ran without
  // it: as off, which differs from on only where objects keep their poses.
  if (!config.options.keep_unmoved) p["static"] = "off";
  if (model.enabled) p["model"] = to_string(model);  // only where on, as static
  // Wherever a GPU phase takes host poses, whether they went up ahead: rows from before it was the
  // default have no such key, and were staged (off).
  if (gpu_takes_host_poses()) p["upload-ahead"] = config.options.uploads_ahead() ? "on" : "off";
  if (uploads_in_form()) p["pose-upload"] = std::string(to_string(config.options.pose_upload));
  if (!python_peer.empty()) {
    // Its own program on poses it holds on its device: timed from the poses there to the pairs there.
    p["motion"] = "resident";
    p["peer"] = python_peer;
    p["peer_version"] = peer_version;
    p["peer_device"] = peer_device;
    for (const char* shared : {"bounds", "tri-test", "frame"}) p.erase(shared);
  }
  if (labelled_scene()) {
    p["scene"] = scene_label;
    p["objects"] = objects();
    p["triangles"] = triangles();
    p["largest_mesh"] = largest_mesh();
  } else if (extreme.empty()) {
    p["scene"] = "brownian-" + speed_name(scene.speed);
    p["objects"] = scene.objects;
    p["triangles"] = scene.triangles;
    p["frames"] = scene.frames;
  } else {
    const Replay& r = find_extreme_scene(extreme).replay;
    p["scene"] = extreme;
    p["objects"] = r.geometry.object_count();
    p["triangles"] = r.geometry.meshes[0].size() + r.geometry.meshes[1].size();
    p["frames"] = r.frame_count();
  }
  if (!python_peer.empty()) return p;
  const BroadStrategy& broad = find_broad(config.broad);
  const bool gpu = broad.device == Device::Gpu ||
                   (!config.narrow.empty() && find_narrow(config.narrow).device == Device::Gpu);
  if (gpu) {
    p["block-size"] = std::to_string(config.options.block_size);
    p["graphs"] = config.options.graphs ? "on" : "off";
    p["chain"] = config.options.chain_phases ? "on" : "off";
  }
  // Every option either strategy declares, resolved: defaults included.
  const OptionValues broad_values(broad.options, config.options.values, broad.name);
  for (const auto& [name, value] : broad_values.all()) p[name] = value;
  if (!config.narrow.empty()) {
    const NarrowStrategy& narrow = find_narrow(config.narrow);
    const OptionValues narrow_values(narrow.options, config.options.values, narrow.name);
    for (const auto& [name, value] : narrow_values.all()) p[name] = value;
  }
  return p;
}

std::string BenchCase::reported_name(const std::string& suite) const {
  // The harness registers each case with UseManualTime, and Iterations where it fixes them.
  return name(suite) + (iterations > 0 ? "/iterations:" + std::to_string(iterations) : "") + "/manual_time";
}

const std::vector<std::string>& suite_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& [name, make] : table()) v.push_back(name);
    return v;
  }();
  return names;
}

double candidates_per_object(const SceneDescription& scene) {
  std::vector<Pose> poses;
  poses.reserve(scene.objects.size());
  for (const ObjectState& o : scene.objects) poses.push_back(pose_of(o));
  const SceneGeometry geometry = scene.geometry();  // the broad phase keeps a view of it
  auto broad = find_broad("cell-sweep").make(StrategyOptions{});
  broad->prepare(geometry);
  std::vector<Pair> pairs;
  broad->find_pairs(poses, pairs);
  return double(pairs.size()) / double(std::max<std::size_t>(scene.objects.size(), 1));
}

// The density by up to four secant steps (the count grows about linearly with it), so that a family's
// frame is compared with uniform work of its amount, not with the 5% scene whatever its crowding. A
// settled pile's neighbours outnumber what a uniform scene reaches below a volume fraction of 0.95:
// there it is the nearest (each row carries its candidate pairs, so the report shows how near).
SceneDescription uniform_like(const SceneDescription& family, std::size_t objects, std::size_t frames) {
  const double target = candidates_per_object(family);
  BrownianOptions o = brownian(objects, 24, Speed::Slow, frames);
  SceneDescription scene = make_brownian(o);
  double density = o.density, count = candidates_per_object(scene);
  double last_density = 0, last_count = 0;
  for (int step = 0; step < 4 && std::abs(count - target) > 0.1 * target; ++step) {
    const double slope = last_density > 0 && density != last_density ? (count - last_count) / (density - last_density)
                                                                     : count / density;
    last_density = density;
    last_count = count;
    density = std::clamp(density + (target - count) / std::max(slope, 1e-12), 1e-6, 0.95);
    o.density = density;
    scene = make_brownian(o);
    count = candidates_per_object(scene);
  }
  return scene;
}

Suite make_suite(const std::string& name) {
  for (const auto& [n, make] : table())
    if (n == name) return make();
  std::string known;
  for (const auto& n : suite_names()) known += (known.empty() ? "" : ", ") + n;
  throw UnsupportedError("unknown suite '" + name + "' (known: " + known + ")");
}

namespace {

bool declares(const OptionSchema& schema, const std::string& option) {
  return std::any_of(schema.begin(), schema.end(), [&](const OptionSpec& s) { return s.name == option; });
}

bool pair_declares(const PipelineConfig& pair, const std::string& option) {
  return declares(find_broad(pair.broad).options, option) ||
         (!pair.narrow.empty() && declares(find_narrow(pair.narrow).options, option));
}

// The strategy pairs measured on the user's scene: the cross product of --broad and --narrow. Without
// --narrow, each broad phase takes the narrow phases that suit it: after a GPU one those for small
// and large meshes, after a CPU one obb-tree; without --broad, every GPU broad phase and cell-sweep.
// A name no strategy has is an error naming the known ones.
std::vector<PipelineConfig> requested_pairs(const std::vector<std::string>& broad,
                                            const std::vector<std::string>& narrow) {
  for (const std::string& name : broad) find_broad(name);
  for (const std::string& name : narrow)
    if (name != "none") find_narrow(name);
  std::vector<std::string> broads = broad;
  if (broads.empty()) {
    for (const auto& b : broad_strategies())
      if (!b.peer && b.device == Device::Gpu) broads.push_back(b.name);
    broads.push_back("cell-sweep");
  }
  std::vector<PipelineConfig> out;
  for (const std::string& b : broads) {
    std::vector<std::string> narrows = narrow;
    if (narrows.empty())
      narrows = find_broad(b).device == Device::Gpu ? std::vector<std::string>{"gpu-all-triangles", "gpu-dfs"}
                                                    : std::vector<std::string>{"obb-tree"};
    for (const std::string& n : narrows) out.push_back(pair_of(b, n == "none" ? "" : n));
  }
  return out;
}

// Every strategy option given is within its domain and declared by a phase of some pair: each case
// takes those its phases declare (with_options).
void check_given_options(const StrategyOptions& given, const std::vector<PipelineConfig>& pairs) {
  require_block_size(given);
  for (const auto& [name, value] : given.values) {
    for (const DeclaredOption& d : declared_options())
      if (d.spec.name == name && !d.spec.accepts(value))
        throw UnsupportedError("--" + name + " is " + d.spec.domain() + ", not '" + value + "'");
    if (std::any_of(pairs.begin(), pairs.end(), [&](const PipelineConfig& p) { return pair_declares(p, name); }))
      continue;
    std::vector<std::string> measured;
    for (const PipelineConfig& p : pairs)
      for (const std::string& strategy : {p.broad, p.narrow})
        if (!strategy.empty() && std::find(measured.begin(), measured.end(), strategy) == measured.end())
          measured.push_back(strategy);
    std::string list;
    for (const std::string& strategy : measured) list += (list.empty() ? "" : ", ") + strategy;
    throw UnsupportedError("--" + name + " is an option of none of the strategies benchmarked (" + list + ")");
  }
}

// A case of `pair` with the options given: the shared ones, and of the strategies' own those either
// phase declares, so that its name and params carry only what it ran with.
PipelineConfig with_options(PipelineConfig pair, const StrategyOptions& given) {
  pair.options = given;
  pair.options.values.clear();
  for (const auto& [name, value] : given.values)
    if (pair_declares(pair, name)) pair.options.values[name] = value;
  return pair;
}

// Why the narrow phase of `pair` cannot run it, where it cannot: a precision it lacks, the world
// frame, or (`sheared`: where a recorded run's poses first are no similarity) a shear.
std::optional<std::string> refused(const PipelineConfig& pair, const std::string& sheared) {
  if (pair.narrow.empty()) return std::nullopt;
  const NarrowStrategy& narrow = find_narrow(pair.narrow);
  const Precision p = pair.options.precision;
  const std::vector<Precision>& modes = narrow.precisions;
  if (std::find(modes.begin(), modes.end(), p) == modes.end()) {
    std::string list;
    for (std::size_t i = 0; i < modes.size(); ++i)
      list += (i == 0 ? "" : i + 1 == modes.size() ? " and " : ", ") + std::string(to_string(modes[i]));
    return pair.narrow + " computes in " + list + ", not " + std::string(to_string(p));
  }
  if (pair.options.frame == Frame::World && !narrow.world_frame) {
    std::string world;
    for (const NarrowStrategy& n : narrow_strategies())
      if (n.world_frame) world += (world.empty() ? "" : ", ") + n.name;
    return pair.narrow + " computes in the first object's frame only (--frame world: " + world + ")";
  }
  if (pair.options.frame == Frame::World && p != Precision::Float && p != Precision::Double)
    return "--frame world is for float and double, not " + std::string(to_string(p));
  if (!sheared.empty() && !narrow.handles_general_affine)
    return pair.narrow + " takes no pose with non-uniform scale or shear, which the run holds (" + sheared + ")";
  return std::nullopt;
}

// A user's file named for itself, or for its folder where its stem is the one collide generate
// writes (`generated`).
std::string input_name(const std::string& path, const std::string& generated) {
  const std::filesystem::path file = std::filesystem::absolute(path).lexically_normal();
  const std::string folder = file.parent_path().filename().string();
  return file.stem() == generated && !folder.empty() ? folder : file.stem().string();
}

// Where a recorded run's poses first are no similarity (non-uniform scale, shear); empty if nowhere.
std::string first_shear(const Replay& replay) {
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    const std::span<const Pose> poses = replay.frame(f);
    for (std::size_t i = 0; i < poses.size(); ++i)
      if (!poses[i].similarity) return "frame " + std::to_string(f) + " object " + std::to_string(i);
  }
  return "";
}

}  // namespace

Suite make_user_scene_suite(const BenchOptions& options) {
  std::vector<PipelineConfig> pairs = requested_pairs(options.broad, options.narrow);
  check_given_options(options.strategy_options, pairs);
  for (PipelineConfig& pair : pairs) pair = with_options(pair, options.strategy_options);
  Suite suite;
  suite.min_time = 0.2;
  SceneCases scene;
  std::size_t largest = 0;
  std::string sheared;
  if (!options.scene_file.empty()) {
    const std::string& path = options.scene_file;
    auto read = std::make_shared<SceneDescription>(read_scene_json(path, mesh_from_spec));
    if (read->objects.size() < 2) throw InputError(path + ": a benchmark needs at least two objects");
    // Replays keep every frame's poses: a large scene replays a few frames.
    read->frames = std::min(read->frames, frames_for(read->objects.size()));
    for (const Mesh& m : read->meshes) largest = std::max(largest, m.size());
    if (options.model.enabled) {
      SceneGeometry modelled = read->geometry();
      suite.modelled = model_shapes(modelled, options.model);
    }
    scene.label = input_name(path, "scene");
    scene.objects = read->objects.size();
    const std::shared_ptr<const SceneDescription> held = read;
    scene.source = [held] { return held; };
    suite.name = "scene-" + scene.label;
    suite.description = "the strategies on the scene file " + path;
  } else {
    const std::string &mesh = options.mesh_file, &trans = options.trans_file;
    const std::size_t objects = recorded_object_count(trans, options.objects);
    if (objects < 2) throw InputError(trans + ": a benchmark needs at least two objects");
    auto read = std::make_shared<Replay>(load_vcollide(mesh, trans, objects));
    // As a scene's: a large run replays its first frames.
    const std::size_t recorded = read->frame_count(), kept = std::min(recorded, frames_for(objects));
    read->poses.resize(kept * objects);
    for (const Mesh& m : read->geometry.meshes) largest = std::max(largest, m.size());
    sheared = first_shear(*read);
    if (options.model.enabled) {
      SceneGeometry modelled = read->geometry;
      suite.modelled = model_shapes(modelled, options.model);
    }
    scene.label = input_name(trans, "trans");
    scene.objects = objects;
    const std::shared_ptr<const Replay> held = read;
    scene.replay = [held] { return held; };
    suite.name = "replay-" + scene.label;
    suite.description =
        "the strategies on the recorded run " + mesh + " and " + trans +
        (kept < recorded ? " (its first " + std::to_string(kept) + " of " + std::to_string(recorded) + " frames)" : "");
  }
  if (options.model.enabled) suite.description += ", its meshes modelled by --model " + to_string(options.model);
  scene.triangles = scene.largest_mesh = largest;
  scene.model = options.model;
  std::vector<PipelineConfig> runnable;
  for (const PipelineConfig& pair : pairs)
    if (const auto why = refused(pair, sheared))
      suite.skipped.push_back(scene_case(scene, pair).name(suite.name) + ": " + *why);
    else runnable.push_back(pair);
  // The oracle (cell-sweep + obb-tree, filtered) on the CPU: affordable up to a few hundred thousand objects.
  const bool errors = scene.objects <= (1u << 18);
  add_scene_cases(suite, scene, runnable, errors);
  if (suite.cases.empty()) {
    std::string why;
    for (const std::string& s : suite.skipped) why += (why.empty() ? "" : "; ") + s;
    throw UnsupportedError("collide bench: no case of " + suite.name + " can run here: " + why);
  }
  if (!errors)
    suite.skipped.push_back(suite.name +
                            ": errors against the oracle not counted above 262,144 objects (its CPU cost)");
  return suite;
}

}  // namespace collide::bench
