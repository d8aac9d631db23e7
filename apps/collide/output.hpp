#pragma once
// How the command-line program reports a run: pairs on stdout, progress and summary on stderr.
#include <cstdio>
#include <string>

#include "pipeline/pipeline.hpp"

namespace collide::cli {

enum class Format { Text, Json };

/// `<frame> <i> <j>` lines, or one JSON document with the same pairs and what produced them.
std::string format_pairs(const RunResult& run, Format format, const PipelineConfig& config, std::size_t objects);

/// A frame counter on stderr: rewritten in place on a terminal, a few plain lines otherwise.
class Progress {
 public:
  Progress(std::size_t frames, bool quiet);
  void frame_done(std::size_t frame);
  void finish();

 private:
  std::size_t frames_;
  bool quiet_, terminal_;
  std::size_t next_report_ = 0;
};

void print_summary(const RunResult& run, const PipelineConfig& config, double seconds);

/// The demo: the V-Collide sample through every strategy that runs here against the exact
/// reference, the earlier CUDA port's correctness scene, and a small strategy comparison. Returns
/// the exit code: non-zero where a strategy disagrees.
int run_demo(std::size_t frames);

/// The folder that holds the built-in scenes (vcollide-nbody/): $COLLIDE_DATA, else
/// share/collide-lab/data beside an installed program, else the source tree's data/.
std::string data_dir();

}  // namespace collide::cli
