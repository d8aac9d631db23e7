#include "generate.hpp"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string_view>
#include <system_error>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/stage.hpp"
#include "generators/families.hpp"
#include "generators/meshes.hpp"
#include "generators/scenes.hpp"
#include "output.hpp"
#include "pipeline/simulation.hpp"

namespace collide::cli {
namespace {

struct Family {
  const char* name;
  const char* summary;
  std::vector<std::string> flags;  ///< its own; the common ones (kCommonFlags) are every family's
};

const std::vector<Family>& families() {
  static const std::vector<Family> list = {
      {"two-spheres", "the earlier CUDA port's correctness case: two spheres meet in frame 46 of 100", {"--triangles"}},
      {"sphere-pairs",
       "pairs of spheres on a lattice, each pair meeting once between frames 25 and 45",
       {"--pairs", "--triangles"}},
      {"brownian",
       "N objects of one size at a volume fraction, Brownian motion in a walled cube",
       {"--objects", "--triangles", "--mesh", "--speed", "--density", "--shape"}},
      {"mixed-sizes",
       "spheres, cubes and tori of sizes log-uniform over --min-size to --max-size, Brownian",
       {"--objects", "--triangles", "--speed", "--density", "--min-size", "--max-size"}},
      {"ground",
       "a fixed height-field terrain under N objects, a --resting fraction of them --gap above it, Brownian",
       {"--objects", "--triangles", "--mesh", "--speed", "--density", "--terrain-triangles", "--bumps", "--relief",
        "--resting", "--gap", "--resting-fixed"}},
      {"pile",
       "N objects stacked in touching layers on fixed floor tiles under gravity and the elastic response: most "
       "contacts persist frame after frame",
       {"--objects", "--triangles", "--mesh", "--speed", "--layers", "--gravity", "--overlap"}},
      {"clusters",
       "--clusters dense balls of objects (--cluster-density) in mostly empty space, Brownian",
       {"--objects", "--triangles", "--mesh", "--speed", "--density", "--clusters", "--cluster-density"}},
      {"big-meshes",
       "pairs of meshes of --triangles each (meant for 10^4 to 10^6; tori at least 21), tori linked like chain "
       "links, blobs, spheres or a mesh file, --gap apart, closing to touch half way through",
       {"--objects", "--triangles", "--mesh", "--speed", "--gap"}},
  };
  return list;
}

const Family& family(const std::string& name) {
  for (const Family& f : families())
    if (name == f.name) return f;
  throw InputError("generate: '" + name + "' is not a scene family");
}

// --mesh takes a generator name or a mesh file; a file is kept by absolute path, so that the
// scene file written elsewhere still finds it.
nlohmann::json mesh_spec_from_flag(const std::string& mesh, std::size_t triangles) {
  for (const char* generator : {"sphere", "capsule", "polytope", "cube", "torus", "blob"})
    if (mesh == generator) {
      nlohmann::json spec{{"generator", mesh}};
      if (triangles && mesh != "cube") spec["triangles"] = triangles;
      // A capsule's cylinder as long as its radius: it is neither sphere-like nor a needle.
      if (mesh == "capsule") {
        spec["radius"] = 0.5;
        spec["half_length"] = 0.5;
      }
      return spec;
    }
  if (!std::filesystem::exists(mesh))
    throw InputError("--mesh " + mesh +
                     ": neither sphere, capsule, polytope, cube, torus, blob nor a mesh file that exists");
  return {{"file", std::filesystem::absolute(mesh).string()}};
}

// What the V-Collide files of a scene would take: the mesh file one block per object unless they
// all share one mesh, the transform file 16 numbers per object and frame (about 16 bytes each at
// 17 significant digits, the last row's short), or the binary pose file's 96 bytes.
double replay_bytes(const SceneDescription& scene, bool binary) {
  const bool shared = std::all_of(scene.objects.begin(), scene.objects.end(),
                                  [&](const ObjectState& o) { return o.mesh == scene.objects.front().mesh; });
  double triangles = 0;
  if (scene.objects.empty()) return 0;
  if (shared) triangles = double(scene.meshes[scene.objects.front().mesh].size());
  else
    for (const ObjectState& o : scene.objects) triangles += double(scene.meshes[o.mesh].size());
  return triangles * 9 * 20 + double(scene.frames) * double(scene.objects.size()) * (binary ? 96 : 16 * 16);
}

// Above this, `--replay auto` writes scene.json alone: the replay files of a million objects'
// hundred frames would be tens of gigabytes, which `collide simulate` recomputes from scene.json.
constexpr double kAutoReplayBytes = 1e9;

std::string megabytes(double bytes) {
  char text[32];
  std::snprintf(text, sizeof text, bytes >= 1e9 ? "%.1f GB" : "%.0f MB", bytes >= 1e9 ? bytes / 1e9 : bytes / 1e6);
  return text;
}

}  // namespace

GenerateCommand::GenerateCommand(CLI::App& parent, const CLI::Validator& positive) {
  std::string names, table;
  for (const Family& f : families()) {
    names += (names.empty() ? "" : ", ") + std::string(f.name);
    std::string flags;
    for (const std::string& flag : f.flags) flags += " " + flag;
    table += "  " + std::string(f.name) + ": " + f.summary + "\n      flags:" + flags + "\n";
  }
  app_ =
      parent.add_subcommand("generate",
                            "write a generated scene (scene.json), and the V-Collide files that replay it (mesh.inp, "
                            "trans) where they are not huge; detects nothing unless the scene has a response");
  app_->footer(
      "Scene families (--out, --seed, --frames, --response, --count, --replay, -q and the strategy flags are "
      "every family's):\n" +
      table +
      "A scene without a response is written from its recorded motion, undetected. A scene with one (pile "
      "always, --response elastic) is simulated, with cell-sweep and obb-tree unless --broad or --narrow "
      "says otherwise. --speed fast: Brownian steps of half a radius a frame, breaking the frame-to-frame "
      "coherence incremental sorts rely on.");
  app_->add_option("family", kind_, "the scene family: " + names + " (below)")->required()->check(CLI::IsMember([&] {
    std::vector<std::string> v;
    for (const Family& f : families()) v.push_back(f.name);
    return v;
  }()));
  app_->add_option("--out", out_dir_, "output folder")->required();
  app_->add_option("--seed", seed_, "random seed (the families that draw)")->capture_default_str();
  app_->add_option("--frames", frames_, "frames of the scene")->check(positive)->capture_default_str();
  app_->add_option("--response", response_, "none or elastic (default: elastic for the spheres and pile, else none)")
      ->check(CLI::IsMember({"none", "elastic"}));
  app_->add_flag("--count", count_, "also count the run's colliding pairs (the scene detected with the strategies)");
  app_->add_option("--replay", replay_,
                   "write mesh.inp and trans: on, off, or auto (when they take under 1 GB; else scene.json alone)")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  pose_format_option_ =
      app_->add_option(
              "--pose-format", pose_format_,
              "the replay's poses: text (V-Collide's transform file, trans) or binary (trans.poses: 96 bytes a "
              "pose, read by collide run --trans as fast as the disk gives it)")
          ->check(CLI::IsMember({"text", "binary"}))
          ->capture_default_str();

  auto own = [&](CLI::Option* option) { flags_[option->get_name()] = option; };
  own(app_->add_option("--objects", objects_,
                       "object count (default 1024; pile 1000; big-meshes 2; ground's terrain and pile's floor "
                       "tiles come on top, fixed)")
          ->check(positive));
  own(app_->add_option("--pairs", pairs_, "sphere-pairs: pair count")->check(positive)->capture_default_str());
  own(app_->add_option("--triangles", triangles_,
                       "triangles of each small object's mesh, about (default 200 two-spheres, 80 sphere-pairs, "
                       "100000 big-meshes, else 24)")
          ->check(positive));
  own(app_->add_option("--mesh", mesh_,
                       "the objects' mesh: sphere (default), capsule, polytope (a random convex one), cube, torus, "
                       "blob, or an .obj / .inp file "
                       "(big-meshes: "
                       "torus (default), blob, sphere or a file)"));
  own(app_->add_option("--shape", shape_,
                       "brownian: mesh; sphere: the sphere mesh's spec says \"shape\": \"sphere\", analytic "
                       "spheres (their tessellation kept) that --narrow spheres decides exactly; box (with --mesh "
                       "cube): analytic boxes that --narrow shapes decides; capsule (with --mesh capsule): analytic "
                       "capsules (their tessellation kept) that --narrow shapes decides; convex (with a --mesh that "
                       "is convex, such as polytope): analytic convex polytopes that --narrow shapes decides")
          ->check(CLI::IsMember({"mesh", "sphere", "box", "capsule", "convex"}))
          ->capture_default_str());
  own(app_->add_option("--speed", speed_, "slow, or fast: Brownian steps of 0.5 radius a frame and spin")
          ->check(CLI::IsMember({"slow", "fast"}))
          ->capture_default_str());
  own(app_->add_option("--density", density_,
                       "volume fraction of the objects' bounding spheres in the world (default 0.05; clusters 0.005)")
          ->check(CLI::Range(1e-9, 0.999)));

  const MixedSizesOptions mixed;
  min_size_ = mixed.min_size;
  max_size_ = mixed.max_size;
  own(app_->add_option("--min-size", min_size_, "mixed-sizes: the least bounding radius")->capture_default_str());
  own(app_->add_option("--max-size", max_size_, "mixed-sizes: the largest bounding radius")->capture_default_str());
  const GroundOptions ground;
  terrain_triangles_ = ground.terrain_triangles;
  bumps_ = ground.bumps;
  relief_ = ground.relief;
  resting_ = ground.resting;
  gap_ = ground.gap;
  own(app_->add_option("--terrain-triangles", terrain_triangles_,
                       "ground: the terrain's triangles, about (2 to 10^8; meant for 10^4 to 10^6)")
          ->check(positive)
          ->capture_default_str());
  own(app_->add_option("--bumps", bumps_, "ground: the terrain's seeded hills and dips (0: flat)")
          ->capture_default_str());
  own(app_->add_option("--relief", relief_, "ground: the terrain's height range, over the world's side")
          ->capture_default_str());
  own(app_->add_option("--resting", resting_, "ground: the fraction of the objects resting on the terrain")
          ->capture_default_str());
  own(app_->add_flag("--resting-fixed", resting_fixed_,
                     "ground: the resting objects never move (a scene mostly at rest)"));
  own(app_->add_option("--gap", gap_,
                       "ground: a resting object's gap above the terrain, in radii (0: touching); big-meshes: the "
                       "gap between a pair, in bounding radii")
          ->capture_default_str());
  const PileOptions pile;
  layers_ = pile.layers;
  gravity_ = pile.gravity;
  overlap_ = pile.overlap;
  own(app_->add_option("--layers", layers_, "pile: layers (0: about the cube root of the objects)")
          ->capture_default_str());
  own(app_->add_option("--gravity", gravity_, "pile: downward acceleration, radii per frame squared")
          ->capture_default_str());
  own(app_->add_option("--overlap", overlap_, "pile: how deep neighbours and the floor overlap at first, in radii")
          ->capture_default_str());
  const ClustersOptions clusters;
  clusters_ = clusters.clusters;
  cluster_density_ = clusters.cluster_density;
  own(app_->add_option("--clusters", clusters_, "clusters: how many")->check(positive)->capture_default_str());
  own(app_->add_option("--cluster-density", cluster_density_,
                       "clusters: volume fraction of the bounding spheres within a cluster's ball")
          ->check(CLI::Range(1e-9, 0.999))
          ->capture_default_str());
}

std::string shell_word(const std::string& word) {
  const bool plain = !word.empty() && std::all_of(word.begin(), word.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || std::strchr("/._-+:,=@%", c);
  });
  if (plain) return word;
  std::string quoted = "'";
  for (char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

std::string invocable_program(const std::string& argv0) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path self = fs::read_symlink("/proc/self/exe", error);
  if (argv0.find('/') != std::string::npos) return argv0;
  // A bare name: the shell ran the first executable of that name on PATH, unless the caller set
  // argv[0] itself; pasted, the name runs this program only if that first one is this one.
  const char* path = std::getenv("PATH");
  std::string_view rest = path ? path : "";
  while (path) {
    const std::size_t colon = rest.find(':');
    const std::string dir(rest.substr(0, colon));
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / argv0;
    if (access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate, error)) {
      if (!self.empty() && fs::equivalent(candidate, self, error)) return argv0;
      break;
    }
    if (colon == std::string_view::npos) break;
    rest.remove_prefix(colon + 1);
  }
  return self.empty() ? argv0 : self.string();
}

int GenerateCommand::run(const std::function<PipelineConfig(const SceneExtent*)>& resolve, bool quiet,
                         const std::string& program) {
  const Family& f = family(kind_);
  for (const auto& [name, option] : flags_)
    if (option->count() && std::find(f.flags.begin(), f.flags.end(), name) == f.flags.end()) {
      std::string allowed;
      for (const std::string& flag : f.flags) allowed += (allowed.empty() ? "" : ", ") + flag;
      throw InputError("generate " + kind_ + ": " + name + " is not one of its flags (" + allowed +
                       ", and every family's)");
    }
  if (pose_format_option_->count() && replay_ == "off")
    throw InputError(
        "generate: --pose-format picks the replay's pose file (trans or trans.poses), and --replay off "
        "writes none");
  resolve(nullptr);  // bad strategy flags fail before any work
  set_stage("generating the %s scene", kind_.c_str());
  auto given = [&](const char* name) { return flags_.at(name)->count() > 0; };
  const Speed speed = speed_ == "fast" ? Speed::Fast : Speed::Slow;
  const auto response_or = [&](ResponseModel fallback) {
    return response_.empty() ? fallback : response_ == "elastic" ? ResponseModel::Elastic : ResponseModel::None;
  };
  const auto mesh_spec = [&]() -> std::optional<nlohmann::json> {
    if (mesh_.empty()) return std::nullopt;
    return mesh_spec_from_flag(mesh_, triangles_);
  };
  // The family's options: its defaults, then the flags given.
  const auto common = [&](auto& o) {
    if (given("--objects")) o.objects = objects_;
    if (given("--triangles")) o.triangles = triangles_;
    o.seed = seed_;
    o.frames = frames_;
    o.speed = speed;
  };
  SceneDescription scene;
  if (kind_ == "two-spheres") {
    scene = make_two_spheres(triangles_ ? triangles_ : 200, frames_, response_or(ResponseModel::Elastic));
  } else if (kind_ == "sphere-pairs") {
    scene = make_sphere_pairs(pairs_, triangles_ ? triangles_ : 80, frames_, seed_,
                              response_or(ResponseModel::Elastic));
  } else if (kind_ == "brownian") {
    BrownianOptions o;
    common(o);
    if (given("--density")) o.density = density_;
    o.response = response_or(ResponseModel::None);
    o.mesh_spec = mesh_spec();
    o.analytic_spheres = shape_ == "sphere";
    if (shape_ == "box") {
      if (mesh_ != "cube") throw InputError("generate brownian: --shape box needs --mesh cube (a box's own mesh)");
      (*o.mesh_spec)["shape"] = "box";
    }
    if (shape_ == "capsule") {
      if (mesh_ != "capsule")
        throw InputError("generate brownian: --shape capsule needs --mesh capsule (a capsule's own mesh)");
      (*o.mesh_spec)["shape"] = "capsule";
    }
    if (shape_ == "convex") {
      if (!o.mesh_spec) throw InputError("generate brownian: --shape convex needs a convex --mesh (such as polytope)");
      (*o.mesh_spec)["shape"] = "convex";
    }
    scene = make_brownian(o);
  } else if (kind_ == "mixed-sizes") {
    MixedSizesOptions o;
    common(o);
    if (given("--density")) o.density = density_;
    o.min_size = min_size_;
    o.max_size = max_size_;
    o.response = response_or(ResponseModel::None);
    scene = make_mixed_sizes(o);
  } else if (kind_ == "ground") {
    GroundOptions o;
    common(o);
    if (given("--density")) o.density = density_;
    o.mesh_spec = mesh_spec();
    o.terrain_triangles = terrain_triangles_;
    o.bumps = bumps_;
    o.relief = relief_;
    o.resting = resting_;
    o.resting_fixed = resting_fixed_;
    if (given("--gap")) o.gap = gap_;
    o.response = response_or(ResponseModel::None);
    scene = make_ground(o);
  } else if (kind_ == "pile") {
    if (response_ == "none")
      throw InputError("generate pile: a pile needs the elastic response (its objects would fall through the floor)");
    PileOptions o;
    common(o);
    o.mesh_spec = mesh_spec();
    o.layers = layers_;
    o.gravity = gravity_;
    o.overlap = overlap_;
    scene = make_pile(o);
  } else if (kind_ == "clusters") {
    ClustersOptions o;
    common(o);
    if (given("--density")) o.density = density_;
    o.mesh_spec = mesh_spec();
    o.clusters = clusters_;
    o.cluster_density = cluster_density_;
    o.response = response_or(ResponseModel::None);
    scene = make_clusters(o);
  } else {
    BigMeshesOptions o;
    common(o);
    if (mesh_ == "torus") o.shape = BigShape::Torus;
    else if (mesh_ == "blob") o.shape = BigShape::Blob;
    else if (mesh_ == "sphere") o.shape = BigShape::Sphere;
    else if (!mesh_.empty()) o.mesh_spec = mesh_spec_from_flag(mesh_, 0);
    if (given("--gap")) o.gap = gap_;
    o.response = response_or(ResponseModel::None);
    scene = make_big_meshes(o);
  }

  std::error_code error;
  std::filesystem::create_directories(out_dir_, error);
  if (error) throw InputError("--out " + out_dir_ + ": cannot create the output folder: " + error.message());
  const std::string dir = out_dir_ + "/";
  set_stage("writing %sscene.json", dir.c_str());
  write_scene_json(dir + "scene.json", scene);
  const bool responds = scene.response != ResponseModel::None;
  const bool binary = pose_format_ == "binary";
  const std::string trans_name = binary ? "trans.poses" : "trans";
  const double bytes = replay_bytes(scene, binary);
  const bool replay = replay_ == "on" || (replay_ == "auto" && bytes <= kAutoReplayBytes);
  const SceneExtent extent = extent_of(scene);
  const PipelineConfig config = resolve(&extent);
  const bool simulates = responds && (replay || count_);
  if (simulates && !quiet)
    std::fprintf(stderr,
                 "the scene has a response, so its motion depends on what is detected: simulating it with %s x %s\n",
                 config.broad.c_str(), config.narrow.c_str());

  std::optional<PoseFileWriter> trans;
  if (replay) {
    set_stage("writing %smesh.inp", dir.c_str());
    write_vcollide_meshes(dir + "mesh.inp", scene.geometry());
    trans.emplace(dir + trans_name, scene.objects.size());
  }
  std::size_t pairs = 0;
  Progress progress(scene.frames, quiet || !(replay || count_));
  if (simulates) {
    SimulationOptions options;
    options.record_poses = false;
    if (trans) options.on_poses = [&](std::size_t, std::span<const Pose> poses) { trans->write(poses); };
    const SimulationResult sim = simulate(scene, config, options, [&](std::size_t f) { progress.frame_done(f); });
    for (const auto& frame : sim.run.frames) pairs += frame.size();
  } else if (!responds && (replay || count_)) {
    const SceneGeometry geometry = scene.geometry();
    std::optional<Pipeline> pipeline;
    if (count_) pipeline.emplace(geometry, config);
    record_motion(scene, [&](std::size_t f, std::span<const Pose> poses) {
      set_stage("recording frame %zu of %zu", f, scene.frames);
      if (trans) trans->write(poses);
      if (pipeline) pairs += pipeline->detect(poses).size();
      progress.frame_done(f);
    });
  }
  progress.finish();
  if (trans) trans->close();
  if (quiet) return 0;

  std::size_t fixed = 0;
  for (const ObjectState& o : scene.objects) fixed += o.fixed;
  std::string what = dir + "scene.json";
  if (replay) what += ", " + dir + "mesh.inp, " + dir + trans_name;
  std::string line = "wrote " + what + ": " + std::to_string(scene.objects.size()) + " objects";
  if (fixed) line += " (" + std::to_string(fixed) + " fixed)";
  line += ", " + std::to_string(scene.frames) + " frames";
  if (count_) line += ", " + std::to_string(pairs) + " colliding pairs (" + config.broad + " x " + config.narrow + ")";
  std::fprintf(stderr, "%s\n", line.c_str());
  // The program as the user ran it, so that the lines run when pasted where they stand.
  const std::string shell = shell_word(invocable_program(program));
  if (replay) {
    std::fprintf(stderr, "replay: %s run --mesh %s --trans %s --objects %zu\n", shell.c_str(),
                 shell_word(dir + "mesh.inp").c_str(), shell_word(dir + trans_name).c_str(), scene.objects.size());
  } else {
    if (replay_ == "auto")
      std::fprintf(stderr, "mesh.inp and %s not written: about %s (--replay on writes them)\n", trans_name.c_str(),
                   megabytes(bytes).c_str());
    std::fprintf(stderr, "simulate: %s simulate --scene %s\n", shell.c_str(), shell_word(dir + "scene.json").c_str());
  }
  return 0;
}

}  // namespace collide::cli
