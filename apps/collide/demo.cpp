// `collide demo`: the Quick start's job. The earlier CUDA port's correctness scene through every CPU strategy,
// then a small comparison table on a Brownian scene, each row checked against the reference.
#include <algorithm>
#include <chrono>
#include <cstdio>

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

}  // namespace

int run_demo(std::size_t frames) {
  int failures = 0;

  // 1. The earlier CUDA port's correctness case, simulated with response: they must meet once, in the middle.
  const SceneDescription spheres = make_two_spheres();
  std::printf("## The earlier CUDA port's correctness case: two spheres of %zu triangles approaching along y (elastic response)\n\n",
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
  std::printf("\n## Strategy comparison: Brownian scene, %zu objects of %zu triangles, slow motion, %zu frames (CPU)\n\n",
              options.objects, brownian.meshes[0].size(), frames);
  std::printf("| broad | narrow | precision | broad ms/frame | narrow ms/frame | candidates/frame | colliding/frame | "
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
