// `collide demo`: the Quick start's job. The V-Collide sample through every strategy that runs here
// against the exact reference; the earlier CUDA port's correctness scene through every CPU
// strategy; then a small comparison table on a Brownian scene, each row checked against the reference.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "generators/scenes.hpp"
#include "output.hpp"
#include "pipeline/simulation.hpp"

namespace collide::cli {
namespace {

std::vector<PipelineConfig> every_cpu_combination(Precision precision) {
  std::vector<PipelineConfig> configs;
  for (const auto& b : broad_strategies())
    for (const auto& n : narrow_strategies())
      if (b.device == Device::Cpu && n.device == Device::Cpu &&
          std::find(n.precisions.begin(), n.precisions.end(), precision) != n.precisions.end()) {
        PipelineConfig c;
        c.broad = b.name;
        c.narrow = n.name;
        c.options.precision = precision;
        configs.push_back(c);
      }
  return configs;
}

std::string colliding_frames(const RunResult& run) {
  std::string s;
  for (std::size_t f = 0; f < run.frames.size(); ++f)
    if (!run.frames[f].empty()) s += (s.empty() ? "" : ", ") + std::to_string(f);
  return s.empty() ? "none" : s;
}

std::size_t pair_count(const RunResult& run) {
  std::size_t n = 0;
  for (const auto& f : run.frames) n += f.size();
  return n;
}

// The sample (20 objects, 100 frames): the exact reference, then each broad phase with the
// reference's narrow phase and each narrow phase with its broad phase, every one in double.
int vcollide_sample() {
  const std::string dir = data_dir() + "/vcollide-nbody";
  const Replay sample = load_vcollide(dir + "/obj20.inp", dir + "/trans", 20);
  PipelineConfig exact;
  exact.broad = kReferenceBroad;
  exact.narrow = kReferenceNarrow;
  exact.options.precision = Precision::Exact;
  const RunResult reference = run_replay(sample, exact, dir + "/trans");
  std::printf("## The V-Collide sample: 20 objects, %zu frames (%s)\n\n", sample.frame_count(), dir.c_str());
  std::printf("exact reference (%s x %s, exact predicates): %zu colliding pairs over the frames\n\n", kReferenceBroad,
              kReferenceNarrow, pair_count(reference));
  std::printf(
      "| phase | strategy | device | colliding pairs | same as the exact reference |\n|---|---|---|---:|---|\n");
  int failures = 0;
  auto row = [&](const char* phase, const std::string& name, Device device, PipelineConfig config) {
    std::string why;
    if (!device_available(device, &why)) {
      std::printf("| %s | %s | gpu | - | not run: %s |\n", phase, name.c_str(), why.c_str());
      return;
    }
    const RunResult run = run_replay(sample, config, dir + "/trans");
    const bool same = run.frames == reference.frames;
    failures += !same;
    std::printf("| %s | %s | %s | %zu | %s |\n", phase, name.c_str(), device == Device::Gpu ? "gpu" : "cpu",
                pair_count(run), same ? "yes" : "NO");
  };
  for (const auto& b : broad_strategies()) {
    PipelineConfig c;
    c.broad = b.name;
    c.narrow = kReferenceNarrow;
    row("broad", b.name, b.device, c);
  }
  for (const auto& n : narrow_strategies()) {
    PipelineConfig c;
    c.broad = kReferenceBroad;
    c.narrow = n.name;
    row("narrow", n.name, n.device, c);
  }
  std::printf("\n");
  return failures;
}

}  // namespace

std::string data_dir() {
  if (const char* given = std::getenv("COLLIDE_DATA")) return given;
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (!error) {
    const std::filesystem::path installed = exe.parent_path().parent_path() / "share" / "collide-lab" / "data";
    if (std::filesystem::exists(installed / "vcollide-nbody")) return installed.string();
  }
  if (std::filesystem::exists(std::filesystem::path(COLLIDE_SOURCE_DATA_DIR) / "vcollide-nbody"))
    return COLLIDE_SOURCE_DATA_DIR;
  throw InputError(
      "the V-Collide sample (vcollide-nbody/) is in none of $COLLIDE_DATA, <prefix>/share/collide-lab/data, " +
      std::string(COLLIDE_SOURCE_DATA_DIR) + ": set COLLIDE_DATA to the folder that holds it");
}

int run_demo(std::size_t frames) {
  int failures = vcollide_sample();

  // 1. The earlier CUDA port's correctness case, simulated with response: they must meet once, in the middle.
  const SceneDescription spheres = make_two_spheres();
  std::printf(
      "## The earlier CUDA port's correctness case: two spheres of %zu triangles approaching along y (elastic "
      "response)\n\n",
      spheres.meshes[0].size());
  std::printf("| broad | narrow | precision | frames in contact |\n|---|---|---|---|\n");
  for (Precision precision : {Precision::Double, Precision::Float})
    for (const PipelineConfig& config : every_cpu_combination(precision)) {
      const SimulationResult sim = simulate(spheres, config);
      const std::string contact = colliding_frames(sim.run);
      const bool ok = contact == "46";
      failures += !ok;
      std::printf("| %s | %s | %s | %s%s |\n", config.broad.c_str(), config.narrow.c_str(),
                  std::string(to_string(precision)).c_str(), contact.c_str(), ok ? "" : " (expected 46)");
    }

  // 2. A small strategy comparison on one recorded Brownian run, every row against the reference.
  BrownianOptions options;
  options.frames = frames;
  const SceneDescription brownian = make_brownian(options);
  PipelineConfig recorder;
  const Replay recorded = simulate(brownian, recorder).replay;
  PipelineConfig reference_config;
  reference_config.broad = kReferenceBroad;
  reference_config.narrow = kReferenceNarrow;
  std::printf(
      "\n## Strategy comparison: Brownian scene, %zu objects of %zu triangles, slow motion, %zu frames (CPU)\n\n",
      options.objects, brownian.meshes[0].size(), frames);
  std::printf(
      "| broad | narrow | precision | broad ms/frame | narrow ms/frame | candidates/frame | colliding/frame | "
      "same pairs as reference |\n|---|---|---|---:|---:|---:|---:|---|\n");
  std::vector<PipelineConfig> rows = every_cpu_combination(Precision::Double);
  PipelineConfig float_row = rows.front();
  float_row.options.precision = Precision::Float;
  rows.push_back(float_row);
  const RunResult reference = run_replay(recorded, reference_config);
  for (const PipelineConfig& config : rows) {
    const RunResult run = run_replay(recorded, config);
    double broad = 0, narrow = 0, candidates = 0, colliding = 0;
    for (std::size_t f = 0; f < run.frames.size(); ++f) {
      broad += run.stats[f].broad_seconds;
      narrow += run.stats[f].narrow_seconds;
      candidates += double(run.stats[f].candidates);
      colliding += double(run.frames[f].size());
    }
    const bool same = run.frames == reference.frames;
    // Only double must match exactly; float is shown for the speed it buys and whether it differs.
    if (config.options.precision == Precision::Double) failures += !same;
    const double n = double(run.frames.size());
    std::printf("| %s | %s | %s | %.3f | %.3f | %.1f | %.1f | %s |\n", config.broad.c_str(), config.narrow.c_str(),
                std::string(to_string(config.options.precision)).c_str(), 1e3 * broad / n, 1e3 * narrow / n,
                candidates / n, colliding / n, same ? "yes" : "NO");
  }
  std::printf("\nreference: %s x %s in double. %s\n", kReferenceBroad, kReferenceNarrow,
              failures ? "SOME STRATEGIES DISAGREE" : "every strategy agrees.");
  return failures ? 1 : 0;
}

}  // namespace collide::cli
