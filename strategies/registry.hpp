#pragma once
// Strategies by name. A strategy's registry entry says what it is (phase, device, summary), which
// options it declares (strategies/options.hpp), how it hands candidates over, and its tuning policy;
// from the entry alone it appears in the command line, the benchmark suites and names, the tests
// that compare every strategy with the reference, the demo and the report.
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "collide/pose.hpp"
#include "collide/precision.hpp"
#include "collide/tri_tri.hpp"
#include "strategies/broad_phase.hpp"
#include "strategies/narrow_phase.hpp"
#include "strategies/options.hpp"

namespace collide {

enum class Device { Cpu, Gpu };

/// What every strategy shares; a strategy's own knobs are in `values`, declared by its schema.
struct StrategyOptions {
  Precision precision = Precision::Double;
  TriTest triangle_test = TriTest::Sat;
  BoundsKind bounds = BoundsKind::Cube;
  Frame frame = Frame::Object;          ///< all-triangles in float or double: the frame it computes in
  int block_size = 256;                 ///< GPU strategies: threads per block of their main kernels
  std::size_t pair_capacity = 1 << 16;  ///< GPU strategies: initial pair buffer; grows on overflow
  bool graphs = true;                   ///< GPU strategies: replay a frame's fixed device work as one CUDA graph
  /// A GPU broad phase feeding a GPU narrow phase: the narrow phase's work queued behind the broad
  /// phase's, which the host does not wait for (one wait a frame instead of two).
  bool chain_phases = true;
  /// --static: an object whose pose is bit-identical to the previous frame's keeps its box (CPU box
  /// broad phases), and a candidate of two such objects keeps last frame's answer (the pipeline, where
  /// the candidates come to the host). Off: everything computed afresh, for comparison.
  bool keep_unmoved = true;
  /// --upload-ahead: a replay's poses held for the device (PinnedPoses: registered with it, or in
  /// the rigid form of --pose-upload in page-locked memory) go up as they are, and a GPU broad phase
  /// uploads the next frame's, where the caller passes them (FramePoses::next), while this frame is
  /// detected. Off: each frame's poses go up in its own time, staged in slices
  /// (docs/decisions/upload-ahead.md).
  bool upload_ahead = true;
  /// --pose-upload: the form in which a GPU phase's poses cross the bus (collide/pose.hpp).
  PoseUpload pose_upload = PoseUpload::Affine;
  /// Whether a replay's held poses go up as they are, and the next frame's ahead.
  bool uploads_ahead() const { return upload_ahead; }
  /// The strategies' own options by name, as given; each strategy resolves those its schema
  /// declares (defaults for the rest).
  GivenOptions values;
};

/// The largest block a GPU strategy's policy may ask for (kernels sizing shared memory by it).
inline constexpr int kMaxBlockSize = 1024;

/// GPU strategies refuse a block size that is no multiple of 32 from 32 to kMaxBlockSize
/// (UnsupportedError).
void require_block_size(const StrategyOptions& options);

/// A strategy's tuning data (auto's thresholds, register caps, ...), recorded with every benchmark.
using Policy = nlohmann::json;

struct BroadStrategy {
  std::string name;
  Device device;
  std::string summary;
  std::function<std::unique_ptr<BroadPhase>(const StrategyOptions&, const OptionValues&)> factory;
  OptionSchema options = {};
  Handoffs offers = {};  ///< beyond host pairs from host poses
  std::function<Policy()> policy = {};
  bool peer = false;  ///< another library's (FCL, Bullet): measured in the peers suite

  /// The strategy with its options resolved against its schema (UnsupportedError for a bad value).
  std::unique_ptr<BroadPhase> make(const StrategyOptions& options) const;
};

struct NarrowStrategy {
  std::string name;
  Device device;
  std::string summary;
  bool handles_general_affine;        ///< poses with non-uniform scale or shear
  std::vector<Precision> precisions;  ///< the modes it computes in; it refuses the others
  std::function<std::unique_ptr<NarrowPhase>(const StrategyOptions&, const OptionValues&)> factory;
  OptionSchema options = {};
  Handoffs takes = {};  ///< beyond host candidates
  /// The precisions in which its answer is refined on the host, from the host's poses: it then
  /// takes candidates on the device with their count known (not queued), and no resident poses.
  std::vector<Precision> refines_on_host = {};
  std::function<Policy()> policy = {};
  bool sorts_its_pairs = false;  ///< collide() leaves `out` sorted: the pipeline need not check
  bool world_frame = false;      ///< computes float and double in world coordinates on request (Frame::World)
  bool peer = false;             ///< another library's (FCL, Bullet): measured in the peers suite

  std::unique_ptr<NarrowPhase> make(const StrategyOptions& options) const;
};

const std::vector<BroadStrategy>& broad_strategies();
const std::vector<NarrowStrategy>& narrow_strategies();
/// Whether a strategy of this device can run here (a GPU one needs a CUDA device); `why` says why not.
bool device_available(Device device, std::string* why = nullptr);

/// Looks a strategy up by name; throws UnsupportedError listing the known names when absent.
const BroadStrategy& find_broad(const std::string& name);
const NarrowStrategy& find_narrow(const std::string& name);

/// Every option any strategy declares, once each (strategies that share a name share its spec),
/// with the strategies that declare it.
struct DeclaredOption {
  OptionSpec spec;
  std::vector<std::string> strategies;
};
std::vector<DeclaredOption> declared_options();

/// Throws UnsupportedError for a given option that neither strategy declares, naming both.
void check_options_known(const GivenOptions& values, const BroadStrategy& broad, const NarrowStrategy* narrow);

/// The threads a pair of phases runs its CPU work on: the `threads` either declares (threads_option),
/// resolved by threads_of; 1 where neither declares it (the peers, linked-list, brute-force, GPU phases).
int pair_threads(const BroadStrategy& broad, const NarrowStrategy* narrow, const GivenOptions& values);

/// The references every other strategy is compared with.
inline constexpr const char* kReferenceBroad = "brute-force";
inline constexpr const char* kReferenceNarrow = "all-triangles";

}  // namespace collide
