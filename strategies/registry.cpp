#include "strategies/registry.hpp"

#include <algorithm>

#include "collide/error.hpp"
#include "strategies/cpu_strategies.hpp"
#if COLLIDE_HAVE_CUDA
#include "gpu/cuda_check.hpp"
#include "strategies/gpu_strategies.hpp"
#endif
#if COLLIDE_HAVE_FCL || COLLIDE_HAVE_BULLET
#include "strategies/peers/peers.hpp"
#endif

namespace collide {

namespace {

// GPU broad phases hand their candidates over on the device, queued or not, and take poses that a
// device motion wrote; GPU narrow phases take them there.
[[maybe_unused]] constexpr Handoffs kGpuBroad{.device = true, .queued = true, .resident = true};
[[maybe_unused]] constexpr Handoffs kGpuNarrow{.device = true, .queued = true};
// GPU narrow phases decide filtered and exact frames in two stages: the conservative test on the
// device, then the CPU strategy's filtered mode on what it could not prove apart.
[[maybe_unused]] const std::vector<Precision> kRefinedOnHost = {Precision::Filtered, Precision::Exact};

}  // namespace

const std::vector<BroadStrategy>& broad_strategies() {
  static const std::vector<BroadStrategy> table = {
    {.name = "linked-list",
     .device = Device::Cpu,
     .summary = "V-Collide's incremental sweep and prune over linked endpoint lists (the baseline)",
     .factory = make_linked_list},
    {.name = "brute-force",
     .device = Device::Cpu,
     .summary = "every pair of boxes (the reference)",
     .factory = make_brute_force},
    {.name = "sort-sweep",
     .device = Device::Cpu,
     .summary = "sort box minima on the axis of largest spread each frame, sweep",
     .factory = make_sort_sweep,
     .options = sort_sweep_options()},
    {.name = "cell-sweep",
     .device = Device::Cpu,
     .summary = "sort by (grid column across the sweep axis, minimum), sweep own and 4 neighbour columns",
     .factory = make_cell_sweep,
     .options = cell_sweep_options(),
     .policy = cell_sweep_policy},
#if COLLIDE_HAVE_CUDA
    {.name = "gpu-brute",
     .device = Device::Gpu,
     .summary = "every pair of boxes, tiled through shared memory (the device reference)",
     .factory = make_gpu_brute,
     .offers = kGpuBroad},
    {.name = "gpu-odd-even",
     .device = Device::Gpu,
     .summary = "odd-even transposition passes repairing the previous frame's order, sweep",
     .factory = make_gpu_odd_even,
     .options = {sweep_axis_option()},
     .offers = kGpuBroad},
    {.name = "gpu-merge-port",
     .device = Device::Gpu,
     .summary = "bottom-up merge sort, one thread per run pair (the earlier CUDA port's), sweep",
     .factory = make_gpu_merge_port,
     .options = {sweep_axis_option()},
     .offers = kGpuBroad},
    {.name = "gpu-merge-path",
     .device = Device::Gpu,
     .summary = "bottom-up merge sort with merge-path partitions, sweep",
     .factory = make_gpu_merge_path,
     .options = {sweep_axis_option()},
     .offers = kGpuBroad},
    {.name = "gpu-radix",
     .device = Device::Gpu,
     .summary = "CUB radix sort of order-preserving integer keys, sweep",
     .factory = make_gpu_radix,
     .options = {sweep_axis_option()},
     .offers = kGpuBroad},
    {.name = "gpu-cell-sweep",
     .device = Device::Gpu,
     .summary = "CUB radix sort by (grid column, minimum), sweep own and 4 neighbour columns",
     .factory = make_gpu_cell_sweep,
     .options = gpu_cell_sweep_options(),
     .offers = kGpuBroad,
     .policy = gpu_cell_sweep_policy},
    {.name = "gpu-lbvh",
     .device = Device::Gpu,
     .summary = "linear BVH built each frame (Karras: Morton codes, CUB radix sort), a stackless walk a box",
     .factory = make_gpu_lbvh,
     .options = {large_boxes_option()},
     .offers = kGpuBroad,
     .policy = gpu_lbvh_policy},
#endif
#if COLLIDE_HAVE_FCL
    {.name = "fcl",
     .device = Device::Cpu,
     .summary = "peer: FCL's DynamicAABBTreeCollisionManager over its own boxes",
     .factory = make_fcl_broad,
     .peer = true},
#endif
#if COLLIDE_HAVE_BULLET
    {.name = "bullet",
     .device = Device::Cpu,
     .summary = "peer: Bullet's btDbvtBroadphase over its own boxes",
     .factory = make_bullet_broad,
     .peer = true},
#endif
  };
  return table;
}

const std::vector<NarrowStrategy>& narrow_strategies() {
  const std::vector<Precision> every = {Precision::Float, Precision::Double, Precision::Conservative,
                                        Precision::Filtered, Precision::Exact};
  static const std::vector<NarrowStrategy> table = {
    {.name = "obb-tree",
     .device = Device::Cpu,
     .summary = "RAPID's OBB trees, 15-axis box test, first contact",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_obb_tree,
     .options = {threads_option()}},
    {.name = "all-triangles",
     .device = Device::Cpu,
     .summary = "every triangle pair (the reference)",
     .handles_general_affine = true,
     .precisions = every,
     .factory = make_all_triangles,
     .options = {threads_option()},
     .world_frame = true},
    {.name = "spheres",
     .device = Device::Cpu,
     .summary = "analytic spheres (and capsules): surfaces meet iff |r1 - r2| <= |c1 - c2| <= r1 + r2; obb-tree for "
                "meshes",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_spheres,
     .options = {threads_option()}},
    {.name = "shapes",
     .device = Device::Cpu,
     .summary = "analytic spheres, boxes, capsules and convex polytopes: surfaces meet (solids overlap, neither "
                "strictly inside the other); obb-tree for meshes (capsules: their triangles)",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_shapes,
     .options = {threads_option()}},
#if COLLIDE_HAVE_CUDA
    {.name = "gpu-bfs",
     .device = Device::Gpu,
     .summary = "the earlier CUDA port's breadth-first walk: a buffer of node-pair tasks, one tree level a kernel",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_gpu_bfs,
     // Its host reads each level's count: it takes candidates on the device, but not queued.
     .takes = {.device = true},
     .refines_on_host = kRefinedOnHost,
     .sorts_its_pairs = true},
    {.name = "gpu-dfs",
     .device = Device::Gpu,
     .summary = "one thread a pair, depth first on a bounded stack (overflow: breadth first)",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_gpu_dfs,
     .options = gpu_stack_options(),
     .takes = kGpuNarrow,
     .refines_on_host = kRefinedOnHost,
     .sorts_its_pairs = true},
    {.name = "gpu-warp",
     .device = Device::Gpu,
     .summary = "one warp a pair, a shared-memory stack of node pairs, a vote at the first hit",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_gpu_warp,
     .options = gpu_warp_options(),
     .takes = kGpuNarrow,
     .refines_on_host = kRefinedOnHost,
     .policy = gpu_warp_policy,
     .sorts_its_pairs = true},
    {.name = "gpu-spheres",
     .device = Device::Gpu,
     .summary = "analytic spheres, capsules and boxes (with --polytopes all, in double and float, every convex "
                "polytope) as themselves on the device; gpu-warp for meshes",
     .handles_general_affine = false,
     .precisions = every,
     .factory = make_gpu_spheres,
     .options = gpu_spheres_options(),
     .takes = kGpuNarrow,
     .refines_on_host = kRefinedOnHost,
     .policy = gpu_warp_policy,
     .sorts_its_pairs = true},
    {.name = "gpu-all-triangles",
     .device = Device::Gpu,
     .summary = "every triangle pair, spread over threads and warps by a layout (small meshes)",
     .handles_general_affine = true,
     .precisions = every,
     .factory = make_gpu_all_triangles,
     .options = gpu_all_triangles_options(),
     .takes = kGpuNarrow,
     .refines_on_host = kRefinedOnHost,
     .policy = gpu_all_triangles_policy,
     .sorts_its_pairs = true,
     .world_frame = true},
#endif
#if COLLIDE_HAVE_FCL
    {.name = "fcl",
     .device = Device::Cpu,
     .summary = "peer: FCL's BVHModel<OBBRSS> meshes, fcl::collide for one contact",
     .handles_general_affine = false,
     .precisions = {Precision::Double},
     .factory = make_fcl_narrow,
     .peer = true},
    {.name = "fcl-obb",
     .device = Device::Cpu,
     .summary = "peer: FCL's BVHModel<OBB> meshes, fcl::collide for one contact",
     .handles_general_affine = false,
     .precisions = {Precision::Double},
     .factory = make_fcl_obb_narrow,
     .peer = true},
#endif
#if COLLIDE_HAVE_BULLET
    {.name = "bullet",
     .device = Device::Cpu,
     .summary = "peer: Bullet's btGImpactMeshShape meshes and GImpact's collision algorithm",
     .handles_general_affine = false,
     .precisions = {Precision::Double},
     .factory = make_bullet_narrow,
     .peer = true},
#endif
  };
  return table;
}

std::unique_ptr<BroadPhase> BroadStrategy::make(const StrategyOptions& options) const {
  return factory(options, OptionValues(this->options, options.values, name));
}

std::unique_ptr<NarrowPhase> NarrowStrategy::make(const StrategyOptions& options) const {
  return factory(options, OptionValues(this->options, options.values, name));
}

Candidates BroadPhase::settle(bool&) { throw UnsupportedError("this broad phase queues no candidates on a device"); }

void BroadPhase::find_pairs(std::span<const Pose> poses, std::vector<Pair>& out) {
  const Candidates c = find({poses}, Handoff::Host);
  out.assign(c.host_pairs.begin(), c.host_pairs.end());
}

Candidates HostBroadPhase::find(const FramePoses& poses, Handoff handoff) {
  if (handoff != Handoff::Host || poses.resident)
    throw UnsupportedError("this broad phase takes poses on the host and hands its candidates over there only");
  find_host(poses.host, pairs_);
  Candidates c;
  c.host_pairs = pairs_;
  c.host_poses = poses.host;
  return c;
}

void HostNarrowPhase::collide(const Candidates& candidates, std::vector<Pair>& out) {
  if (candidates.where != Handoff::Host) throw UnsupportedError("this narrow phase takes candidates on the host only");
  collide_host(candidates.host_poses, candidates.host_pairs, out);
}

void require_block_size(const StrategyOptions& options) {
  if (options.block_size < 32 || options.block_size > kMaxBlockSize || options.block_size % 32)
    throw UnsupportedError("block size must be a multiple of 32 from 32 to " + std::to_string(kMaxBlockSize) +
                           ", not " + std::to_string(options.block_size));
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
#if !COLLIDE_HAVE_CUDA
  known += "; the GPU strategies are not in this build: configured without CUDA";
#endif
  throw UnsupportedError("unknown " + std::string(phase) + " strategy '" + name + "' (known: " + known + ")");
}

template <class Table>
void collect_options(const Table& table, std::vector<DeclaredOption>& out) {
  for (const auto& strategy : table)
    for (const OptionSpec& spec : strategy.options) {
      auto it = std::find_if(out.begin(), out.end(), [&](const DeclaredOption& d) { return d.spec.name == spec.name; });
      if (it == out.end()) {
        out.push_back({spec, {strategy.name}});
      } else {
        // One name, one meaning: a flag means the same to every strategy that declares it.
        if (it->spec.default_value != spec.default_value || it->spec.choices != spec.choices ||
            it->spec.min != spec.min || it->spec.max != spec.max || it->spec.key() != spec.key())
          throw std::logic_error("option --" + spec.name + " is declared differently by " + it->strategies.front() +
                                 " and " + strategy.name);
        it->strategies.push_back(strategy.name);
      }
    }
}

bool declares(const OptionSchema& schema, const std::string& name) {
  return std::any_of(schema.begin(), schema.end(), [&](const OptionSpec& s) { return s.name == name; });
}

}  // namespace

const BroadStrategy& find_broad(const std::string& name) { return find_in(broad_strategies(), name, "broad"); }
const NarrowStrategy& find_narrow(const std::string& name) { return find_in(narrow_strategies(), name, "narrow"); }

std::vector<DeclaredOption> declared_options() {
  std::vector<DeclaredOption> out;
  collect_options(broad_strategies(), out);
  collect_options(narrow_strategies(), out);
  return out;
}

int pair_threads(const BroadStrategy& broad, const NarrowStrategy* narrow, const GivenOptions& values) {
  const std::string& name = threads_option().name;
  // Both phases declare it alike (declared_options), so either one's resolution is the pair's.
  if (declares(broad.options, name)) return threads_of(OptionValues(broad.options, values, broad.name));
  if (narrow && declares(narrow->options, name)) return threads_of(OptionValues(narrow->options, values, narrow->name));
  return 1;
}

void check_options_known(const GivenOptions& values, const BroadStrategy& broad, const NarrowStrategy* narrow) {
  for (const auto& [name, value] : values)
    if (!declares(broad.options, name) && !(narrow && declares(narrow->options, name)))
      throw UnsupportedError("--" + name + " is an option of neither broad phase '" + broad.name + "'" +
                             (narrow ? " nor narrow phase '" + narrow->name + "'" : std::string()));
}

}  // namespace collide
