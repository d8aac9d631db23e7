#pragma once
// `collide generate`: every scene family and its flags, and writing a scene without detecting it.
#include <CLI/CLI.hpp>
#include <functional>
#include <map>
#include <string>

#include "collide/precision_choice.hpp"
#include "pipeline/pipeline.hpp"

namespace collide::cli {

/// A word as the shell reads it back: unchanged where it holds nothing the shell would split or
/// expand, otherwise in single quotes.
std::string shell_word(const std::string& word);
/// The program as a command pasted where the user stands runs it: argv[0] where it names a path
/// (relative to the working directory) or a program that PATH finds as this one; otherwise this
/// program's own path (/proc/self/exe), as argv[0] then names nothing the shell would find.
std::string invocable_program(const std::string& argv0);

class GenerateCommand {
 public:
  /// Adds the subcommand and its flags to `app`; `positive` checks the counts.
  GenerateCommand(CLI::App& app, const CLI::Validator& positive);
  CLI::App* app() const { return app_; }

  /// Builds the scene, writes scene.json and, where asked, the replay files and the pair count.
  /// `resolve` gives the strategies that simulate or count (the subcommand's --broad and the
  /// rest), checked without a scene first (nullptr); `program` is argv[0], for the lines it prints.
  int run(const std::function<PipelineConfig(const SceneExtent*)>& resolve, bool quiet, const std::string& program);

 private:
  CLI::App* app_;
  CLI::Option* pose_format_option_;  // given or not: --replay off writes no pose file
  std::string kind_, out_dir_, speed_ = "slow", response_, mesh_, shape_ = "mesh", replay_ = "auto",
                               pose_format_ = "text";
  std::size_t objects_ = 0, triangles_ = 0, frames_ = 100, pairs_ = 512;
  double density_ = 0;
  uint64_t seed_ = 1;
  bool count_ = false, resting_fixed_ = false;
  // The families' own flags, by name, with their values (defaults from the options structs).
  std::map<std::string, CLI::Option*> flags_;
  double min_size_, max_size_, relief_, resting_, gap_, gravity_, overlap_, cluster_density_;
  std::size_t terrain_triangles_, bumps_, layers_, clusters_;
};

}  // namespace collide::cli
