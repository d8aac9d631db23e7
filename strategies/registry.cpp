#include "registry.hpp"

#include "collide/error.hpp"
#include "cpu_strategies.hpp"
#if COLLIDE_HAVE_CUDA
#include "gpu/cuda_check.hpp"
#include "gpu_strategies.hpp"
#endif
#if COLLIDE_HAVE_FCL || COLLIDE_HAVE_BULLET
#include "peers/peers.hpp"
#endif

namespace collide {

const std::vector<BroadStrategy>& broad_strategies() {
  static const std::vector<BroadStrategy> table = {
      {"linked-list", Device::Cpu, "V-Collide's incremental sweep and prune over linked endpoint lists (the baseline)",
       make_linked_list},
      {"brute-force", Device::Cpu, "every pair of boxes (the reference)", make_brute_force},
      {"sort-sweep", Device::Cpu, "sort box minima on the axis of largest spread each frame, sweep", make_sort_sweep},
      {"cell-sweep", Device::Cpu, "sort by (grid column across the sweep axis, minimum), sweep own and 4 neighbour columns",
       make_cell_sweep},
#if COLLIDE_HAVE_CUDA
      {"gpu-brute", Device::Gpu, "every pair of boxes, tiled through shared memory (the device reference)", make_gpu_brute},
      {"gpu-odd-even", Device::Gpu, "odd-even transposition passes repairing the previous frame's order, sweep",
       make_gpu_odd_even},
      {"gpu-merge-port", Device::Gpu, "bottom-up merge sort, one thread per run pair (the earlier CUDA port's), sweep", make_gpu_merge_port},
      {"gpu-merge-path", Device::Gpu, "bottom-up merge sort with merge-path partitions, sweep", make_gpu_merge_path},
      {"gpu-radix", Device::Gpu, "CUB radix sort of order-preserving integer keys, sweep", make_gpu_radix},
      {"gpu-cell-sweep", Device::Gpu, "CUB radix sort by (grid column, minimum), sweep own and 4 neighbour columns",
       make_gpu_cell_sweep},
#endif
#if COLLIDE_HAVE_FCL
      {"fcl", Device::Cpu, "peer: FCL's DynamicAABBTreeCollisionManager over its own boxes", make_fcl_broad, true},
#endif
#if COLLIDE_HAVE_BULLET
      {"bullet", Device::Cpu, "peer: Bullet's btDbvtBroadphase over its own boxes", make_bullet_broad, true},
#endif
  };
  return table;
}

const std::vector<NarrowStrategy>& narrow_strategies() {
  const std::vector<Precision> every = {Precision::Float, Precision::Double, Precision::Conservative,
                                        Precision::Filtered, Precision::Exact};
  static const std::vector<NarrowStrategy> table = {
      {"obb-tree", Device::Cpu, "RAPID's OBB trees, 15-axis box test, first contact", false, every, make_obb_tree},
      {"all-triangles", Device::Cpu, "every triangle pair (the reference)", true, every, make_all_triangles, false,
       true},
#if COLLIDE_HAVE_CUDA
      {"gpu-bfs", Device::Gpu, "the earlier CUDA port's breadth-first walk: a buffer of node-pair tasks, one tree level a kernel", false, every,
       make_gpu_bfs},
      {"gpu-dfs", Device::Gpu, "one thread a pair, depth first on a bounded stack (overflow: breadth first)", false, every,
       make_gpu_dfs},
      {"gpu-warp", Device::Gpu, "one warp a pair, a shared-memory stack of node pairs, a vote at the first hit", false, every,
       make_gpu_warp},
      {"gpu-all-triangles", Device::Gpu, "one thread a pair, every triangle pair (small meshes)", true, every,
       make_gpu_all_triangles, false, true},
#endif
#if COLLIDE_HAVE_FCL
      {"fcl", Device::Cpu, "peer: FCL's BVHModel<OBBRSS> meshes, fcl::collide for one contact", false, {Precision::Double},
       make_fcl_narrow, true},
      {"fcl-obb", Device::Cpu, "peer: FCL's BVHModel<OBB> meshes, fcl::collide for one contact", false, {Precision::Double},
       make_fcl_obb_narrow, true},
#endif
#if COLLIDE_HAVE_BULLET
      {"bullet", Device::Cpu, "peer: Bullet's btGImpactMeshShape meshes and GImpact's collision algorithm", false,
       {Precision::Double}, make_bullet_narrow, true},
#endif
  };
  return table;
}

DeviceCandidates BroadPhase::find_device_pairs(std::span<const Pose>) {
  throw UnsupportedError("this broad phase keeps no pairs on a device");
}

DeviceCandidates BroadPhase::queue_device_pairs(std::span<const Pose>) {
  throw UnsupportedError("this broad phase queues no pairs on a device");
}

DeviceCandidates BroadPhase::finish_queued_pairs(bool&) {
  throw UnsupportedError("this broad phase queues no pairs on a device");
}

DeviceCandidates BroadPhase::queue_resident_pairs(const ResidentPoses&) {
  throw UnsupportedError("this broad phase takes no poses from a device");
}

void NarrowPhase::collide_device(const DeviceCandidates&, std::vector<Pair>&) {
  throw UnsupportedError("this narrow phase takes no pairs from a device");
}

void require_block_size(const StrategyOptions& options) {
  if (options.block_size < 32 || options.block_size > kMaxBlockSize || options.block_size % 32)
    throw UnsupportedError("block size must be a multiple of 32 from 32 to " + std::to_string(kMaxBlockSize) + ", not " +
                           std::to_string(options.block_size));
}

void require_stack_depth(const StrategyOptions& options) {
  if (options.stack_depth < 1 || options.stack_depth > StrategyOptions::kMaxStackDepth)
    throw UnsupportedError("stack depth must be from 1 to " + std::to_string(StrategyOptions::kMaxStackDepth) +
                           ", not " + std::to_string(options.stack_depth));
}

void require_sweep_axis(const StrategyOptions& options) {
  if (options.sweep_axis < -1 || options.sweep_axis > 2)
    throw UnsupportedError("sweep axis must be -1 (largest spread), 0, 1 or 2, not " + std::to_string(options.sweep_axis));
}

bool device_available(Device device, std::string* why) {
  if (device == Device::Cpu) return true;
#if COLLIDE_HAVE_CUDA
  std::string reason;
  if (cuda_device_available(reason)) return true;
  if (why) *why = reason;
#else
  if (why) *why = "built without CUDA";
#endif
  return false;
}

namespace {

template <class Table>
const auto& find_in(const Table& table, const std::string& name, const char* phase) {
  for (const auto& s : table)
    if (s.name == name) return s;
  std::string known;
  for (const auto& s : table) known += (known.empty() ? "" : ", ") + s.name;
  throw UnsupportedError("unknown " + std::string(phase) + " strategy '" + name + "' (known: " + known + ")");
}

}  // namespace

const BroadStrategy& find_broad(const std::string& name) { return find_in(broad_strategies(), name, "broad"); }
const NarrowStrategy& find_narrow(const std::string& name) { return find_in(narrow_strategies(), name, "narrow"); }

}  // namespace collide
