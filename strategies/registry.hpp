#pragma once
// Strategies by name. A new strategy adds one entry here and appears in the command line, the
// tests that compare every strategy with the reference, and the demo table.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "broad_phase.hpp"
#include "collide/precision.hpp"
#include "collide/tri_tri.hpp"
#include "narrow_phase.hpp"

namespace collide {

enum class Device { Cpu, Gpu };

/// gpu-all-triangles' layouts. Warp: a warp a pair, lanes over b's triangles (frames too small to
/// fill the card). Thread: a thread a pair, every triangle pair in turn up to the first contact.
/// Batched: a thread a pair whose lanes run their box tests until each holds a triangle pair for
/// the full test, then run those full tests together (a thread a pair runs the union of its
/// lanes' full tests one after another). Pooled: a warp takes 32 pairs, each lane boxes its own
/// pair's rows in step with the others, then the warp deals out the surviving rows of all 32 a
/// row a lane, every pair's first row before any pair's second, and the triangle pairs whose
/// boxes overlap a full test a lane (a thread a pair leaves lanes idle behind the warp's longest
/// pair and runs each kind of work with the few lanes that need it). Listed: a thread a pair lists the triangle pairs whose
/// boxes overlap, then one full test a thread; measured slower than a thread a pair at 1M objects
/// of 24 triangles (its boxes twice over and no early exit cost more than the idle lanes), kept as
/// the comparison. Spread: a warp a pair, each lane boxing a row of b's triangles against a's,
/// then the triangle pairs whose boxes overlap shared out a full test a lane (where the warp
/// layout's lanes each run their own row's full tests, the longest row setting the time). Auto:
/// spread below a few times the threads the card holds, else pooled.
enum class TriangleLayout { Auto, Warp, Thread, Batched, Pooled, Listed, Spread };
inline constexpr TriangleLayout kTriangleLayouts[] = {TriangleLayout::Auto,   TriangleLayout::Warp,
                                                      TriangleLayout::Thread, TriangleLayout::Batched,
                                                      TriangleLayout::Pooled, TriangleLayout::Listed,
                                                      TriangleLayout::Spread};

inline const char* to_string(TriangleLayout l) {
  switch (l) {
    case TriangleLayout::Warp: return "warp";
    case TriangleLayout::Thread: return "thread";
    case TriangleLayout::Batched: return "batched";
    case TriangleLayout::Pooled: return "pooled";
    case TriangleLayout::Listed: return "listed";
    case TriangleLayout::Spread: return "spread";
    default: return "auto";
  }
}
inline std::vector<std::string> triangle_layout_names() {
  std::vector<std::string> names;
  for (TriangleLayout l : kTriangleLayouts) names.emplace_back(to_string(l));
  return names;
}

/// gpu-cell-sweep's choices of threads an object's sweep takes (StrategyOptions::sweep_threads);
/// 0 is auto.
inline constexpr int kSweepThreadChoices[] = {0, 1, 5, 32};

/// gpu-cell-sweep, --one-block on: a frame's keys, sort, column starts and sweep in one block of
/// kOneBlockThreads, its keys, objects and sorted boxes in shared memory (frames of up to
/// kOneBlockObjects): one launch for four. Measured slower than the several kernels on an H100
/// (1fe04f0, broad device time at 4096 objects 110 us against 45: the sweep's arithmetic on one SM
/// outweighs the launches it saves), so off by default and kept as the comparison.
inline constexpr unsigned kOneBlockThreads = 1024;
inline constexpr uint32_t kOneBlockObjects = 4 * kOneBlockThreads;

/// gpu-all-triangles' choices of registers a thread of its warp, batched, pooled and spread kernels
/// may use (StrategyOptions::register_cap); 0 is the compiler's choice.
inline constexpr int kRegisterCapChoices[] = {0, 128};
/// StrategyOptions::register_cap's default: the layout's own choice (auto_register_cap).
inline constexpr int kRegisterCapAuto = -1;
/// The layouts whose kernels are compiled capped as well; the others ignore the cap.
constexpr bool takes_register_cap(TriangleLayout layout) {
  return layout == TriangleLayout::Warp || layout == TriangleLayout::Batched || layout == TriangleLayout::Pooled ||
         layout == TriangleLayout::Spread;
}
/// The cap a layout takes by default: 128 for the warp, pooled and spread layouts, whose warps
/// then hide each other's latency twice as many to an SM, and whose frames of a warp a candidate
/// fit the card in half the waves (on an H100 at dfd281a, double, 1M x 24 over 20 frames, narrow
/// device time a frame capped against not: pooled 1.13 ms against 1.33, spread 2.93 against
/// 4.23, warp 3.68 against 5.75; at 4096 x 24 spread 23 us against 26, warp 37 against 40; in
/// float, whose kernels fit in 128 registers, no change); the compiler's choice for batched, whose
/// spills cost more than its warps gain (1.99 ms against 1.79 at 1M).
constexpr int auto_register_cap(TriangleLayout layout) {
  return layout == TriangleLayout::Batched ? 0 : kRegisterCapChoices[1];
}

struct StrategyOptions {
  Precision precision = Precision::Double;
  TriTest triangle_test = TriTest::Sat;
  BoundsKind bounds = BoundsKind::Cube;
  int block_size = 256;  ///< GPU strategies: threads per block of their main kernels (a policy)
  int sweep_axis = -1;   ///< sweep strategies: 0, 1, 2, or -1 for the axis of largest spread
  /// gpu-cell-sweep: threads an object's sweep takes, 1 (its five columns in turn), 5 (a column
  /// each: five shorter chains of dependent loads) or 32 (a warp, its lanes reading 32 positions
  /// of a column at once): the last two for frames too small to fill the card. 0 (auto): 32 up to
  /// 1/128 of the card's resident threads in objects, 5 up to 1/8, else 1.
  int sweep_threads = 0;
  bool one_block = false;  ///< gpu-cell-sweep: a frame of few objects in one block (kOneBlockObjects)
  std::size_t pair_capacity = 1 << 16;  ///< GPU strategies: initial pair buffer; grows on overflow
  bool graphs = true;  ///< GPU strategies: replay a frame's fixed device work as one CUDA graph
  /// A GPU broad phase feeding a GPU narrow phase: the narrow phase's work queued behind the broad
  /// phase's, which the host does not wait for (one wait a frame instead of two).
  bool chain_phases = true;
  /// gpu-dfs: node pairs its per-thread stack holds (1 to kMaxStackDepth); gpu-warp's shared stack
  /// holds 16 times as many a warp. A pair that fills its stack is settled by the BFS walk instead.
  int stack_depth = 32;
  static constexpr int kMaxStackDepth = 64;
  Frame frame = Frame::Object;  ///< all-triangles in float or double: the frame it computes in
  /// gpu-all-triangles: how a frame's triangle pairs spread over threads (TriangleLayout).
  TriangleLayout triangle_layout = TriangleLayout::Auto;
  /// gpu-all-triangles, warp, batched, pooled and spread layouts: registers a thread may use. 0: the
  /// compiler's choice (about 200 in double: 8 warps an SM); 128: 16 warps an SM, spilling the rest
  /// to local memory (double only: float needs fewer); kRegisterCapAuto: auto_register_cap.
  int register_cap = kRegisterCapAuto;
  /// gpu-all-triangles, listed: triangle pairs its list holds at first (0: eight a candidate). It
  /// grows after a frame that wanted more; a pair that does not fit is decided by its own thread.
  std::size_t triangle_work_capacity = 0;
};

/// The largest block a GPU strategy's policy may ask for (kernels sizing shared memory by it).
inline constexpr int kMaxBlockSize = 1024;

/// GPU strategies refuse a block size that is no multiple of 32 from 32 to kMaxBlockSize
/// (UnsupportedError).
void require_block_size(const StrategyOptions& options);

/// Bounded-stack strategies refuse a stack depth outside 1 to kMaxStackDepth (UnsupportedError).
void require_stack_depth(const StrategyOptions& options);

/// Sweep strategies refuse an axis other than -1, 0, 1 or 2 with an UnsupportedError.
void require_sweep_axis(const StrategyOptions& options);

struct BroadStrategy {
  std::string name;
  Device device;
  std::string summary;
  std::function<std::unique_ptr<BroadPhase>(const StrategyOptions&)> make;
  bool peer = false;  ///< another library's (FCL, Bullet): measured in the peers suite
};

struct NarrowStrategy {
  std::string name;
  Device device;
  std::string summary;
  bool handles_general_affine;  ///< poses with non-uniform scale or shear
  std::vector<Precision> precisions;  ///< the modes it computes in; it refuses the others
  std::function<std::unique_ptr<NarrowPhase>(const StrategyOptions&)> make;
  bool peer = false;  ///< another library's (FCL, Bullet): measured in the peers suite
  bool world_frame = false;  ///< computes float and double in world coordinates on request (Frame::World)
};

const std::vector<BroadStrategy>& broad_strategies();
/// Whether a strategy of this device can run here (a GPU one needs a CUDA device); `why` says why not.
bool device_available(Device device, std::string* why = nullptr);
const std::vector<NarrowStrategy>& narrow_strategies();

/// Looks a strategy up by name; throws UnsupportedError listing the known names when absent.
const BroadStrategy& find_broad(const std::string& name);
const NarrowStrategy& find_narrow(const std::string& name);

/// The references every other strategy is compared with.
inline constexpr const char* kReferenceBroad = "brute-force";
inline constexpr const char* kReferenceNarrow = "all-triangles";

}  // namespace collide
