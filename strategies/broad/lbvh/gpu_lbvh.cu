// broad `gpu-lbvh`: a linear BVH over the boxes, built on the device every frame (Karras 2012), so
// that no box size or grid is assumed. A frame: the boxes, with the reduction of their extent (the
// Morton grid's bounds); a 63-bit Morton code of each box centre; CUB's radix sort of (code, object);
// the internal nodes from the sorted codes, one thread a node (lbvh_tree.cuh); the node boxes
// bottom up, one thread a leaf, the second child to arrive at a node making its box; then one
// thread a leaf walks the tree with its own box and emits its pairs.
//
// Each pair is met once, by the leaf earlier in sorted order: its walk starts at its rope, after
// its own subtree, and so meets exactly the leaves after it. A filter by object id (i < j) would
// walk the whole tree from every leaf, the leaf's own ancestors (which all overlap it) included,
// and find each pair twice to keep it once.
//
// The walk is stackless: each node holds its rope (the next node in depth-first order outside its
// subtree), so a tree of any depth is walked in full, without a stack bound to prove or to
// overflow. Node boxes are float offsets from the frame's minimum corner, rounded outward: a float
// miss proves two boxes apart, a float overlap by more than a float step proves them touching,
// and only the rest read the double boxes (closed boxes: touching counts), so the pairs are exactly
// the brute force's.
//
// The few largest boxes (a container, a floor or a terrain under many small objects: cell_sweep.hpp's
// large_boxes, the boxes the cell sweep leaves out of its grid) stay out of the walks: one thread
// would otherwise walk most of the tree from such a leaf, its frame bound by one chain of dependent
// loads. They take the largest code and sort last, at [n - count, n); their leaves hold an empty box,
// which no walk enters and no node above widens by; and every leaf tests them directly, those after
// it there, as the cell sweep's boxes test the ones it leaves out (--large-boxes in-grid: in the walks).
#include <algorithm>
#include <cub/device/device_radix_sort.cuh>

#include "strategies/broad/float_bounds.cuh"
#include "strategies/broad/gpu_broad_phase.cuh"
#include "strategies/broad/lbvh/lbvh_tree.cuh"
#include "strategies/gpu_strategies.hpp"

namespace collide {
namespace {

using gpu::PairSink;

/// A node as the walk reads it, one 32-byte sector: its box as float offsets from the frame's
/// minimum corner, rounded outward; `link`, an internal node's left child or a leaf's object; and
/// its rope.
struct alignas(16) NodeRecord {
  float lo[3], hi[3];
  uint32_t link, rope;
};
static_assert(sizeof(NodeRecord) == 32);

using gpu::load_record;  // a record written by an earlier kernel
using gpu::store_record;

/// A record written by another thread of this kernel (seen through its fence and our atomic): read
/// from L2, past an L1 that may hold an older copy.
__device__ __forceinline__ NodeRecord load_record_coherent(const NodeRecord* from) {
  NodeRecord r;
  const auto* in = reinterpret_cast<const uint4*>(from);
  auto* words = reinterpret_cast<uint4*>(&r);
  words[0] = __ldcg(in);
  words[1] = __ldcg(in + 1);
  return r;
}

/// The frame's minimum corner, the origin of the records' offsets, exactly as the boxes reduced it.
__device__ __forceinline__ void frame_origin(const gpu::ReducedExtent& extent, double (&origin)[3]) {
  for (int k = 0; k < 3; ++k) origin[k] = gpu::unordered(~extent.not_lo[k]);
}

/// A leaf's record: its box's float offsets rounded outward (float_bounds.cuh).
__device__ __forceinline__ NodeRecord leaf_record(const Aabb& b, const double (&origin)[3], uint32_t object,
                                                  uint32_t rope) {
  NodeRecord r;
  gpu::outward_offsets(b, origin, r.lo, r.hi);
  r.link = object;
  r.rope = rope;
  return r;
}

/// The code of the boxes left out of the walks, which no other box takes: they sort last.
constexpr uint64_t kLeftOutCode = (uint64_t(1) << lbvh::kCodeBits) - 1;

/// A leaf left out of the walks: a box no walk enters (its minima above its maxima), its object and
/// rope kept.
__device__ __forceinline__ NodeRecord left_out_record(uint32_t object, uint32_t rope) {
  NodeRecord r;
  for (int k = 0; k < 3; ++k) {
    r.lo[k] = INFINITY;
    r.hi[k] = -INFINITY;
  }
  r.link = object;
  r.rope = rope;
  return r;
}

// Each object's code from its box centre on a grid of 2^21 cells an axis over the frame's extent;
// ids in object order (the sort's values). Each block's first thread finds the boxes left out (the
// same in every block, from the extent's size classes); the first block's also writes their count.
__global__ void morton_codes(const Aabb* boxes, uint32_t n, const gpu::ReducedExtent* extent, LargeBoxPolicy policy,
                             bool apart, uint64_t* codes, uint32_t* ids, uint32_t* left_out_count) {
  gpu::wait_for_previous_kernel();  // the box kernel's (launch_dependent)
  gpu::let_next_kernel_start();
  __shared__ uint32_t large_count;
  __shared__ int large_from_bin;
  const FrameExtent e = gpu::decode(*extent);
  if (threadIdx.x == 0) {
    const LargeBoxes large = apart ? large_boxes(extent->size_bins, n, e, policy) : LargeBoxes{};
    large_count = large.count;
    large_from_bin = large.from_bin;
    if (blockIdx.x == 0) *left_out_count = large.count;
  }
  __syncthreads();
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const Aabb b = boxes[i];
  if (large_count && cells::size_bin(b) >= large_from_bin) {
    codes[i] = kLeftOutCode;
  } else {
    uint32_t cell[3];
    for (int k = 0; k < 3; ++k)
      cell[k] = lbvh::grid_cell(0.5 * (b.lo[k] + b.hi[k]), e.lo[k], lbvh::grid_scale(e.lo[k], e.hi[k]));
    const uint64_t code = lbvh::morton_code(cell[0], cell[1], cell[2]);
    codes[i] = code < kLeftOutCode ? code : kLeftOutCode - 1;
  }
  ids[i] = i;
}

// One thread an internal node (n - 1 of them): its children, and each child's parent; its last
// leaf, for its rope; after_split[split], its right child, for the ropes of the nodes whose leaves
// end at split; and its arrival count zeroed for build_boxes. Every index is written by one thread:
// each node but the root has one parent, each split one node.
__global__ void build_nodes(const uint64_t* codes, uint32_t n, uint2* children, uint32_t* parent, uint32_t* last,
                            uint32_t* after_split, uint32_t* arrivals) {
  gpu::wait_for_previous_kernel();  // the sort's (launch_dependent)
  gpu::let_next_kernel_start();
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i + 1 >= n) return;
  const lbvh::InternalNode node = lbvh::internal_node(codes, n, i);
  children[i] = make_uint2(node.left, node.right);
  parent[node.left] = i;
  parent[node.right] = i;
  last[i] = node.last;
  after_split[node.split] = node.right;
  arrivals[i] = 0;
}

// One thread a leaf (sorted position k): the leaf's record (empty where the leaf is left out of the
// walks), then up the tree. A thread that arrives at a node first leaves it to its sibling's
// thread; the second makes the node's record from its own box and the sibling's, and goes on up.
// Each record is written before the fence and the atomic that let its reader past, and read past
// L1 after them.
__global__ void build_boxes(const Aabb* boxes, const uint32_t* ids, uint32_t n, const gpu::ReducedExtent* extent,
                            const uint2* children, const uint32_t* parent, const uint32_t* last,
                            const uint32_t* after_split, const uint32_t* left_out_count, uint32_t* arrivals,
                            NodeRecord* nodes) {
  gpu::wait_for_previous_kernel();  // build_nodes' (launch_dependent)
  gpu::let_next_kernel_start();
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  double origin[3];
  frame_origin(*extent, origin);
  const uint32_t id = ids[k];
  uint32_t node = lbvh::leaf_node(n, k);
  const uint32_t rope = lbvh::rope(k, n, after_split);
  NodeRecord r = k >= n - *left_out_count ? left_out_record(id, rope) : leaf_record(boxes[id], origin, id, rope);
  store_record(nodes + node, r);
  while (node != 0) {
    const uint32_t p = parent[node];
    __threadfence();                               // this node's record before the count
    if (atomicAdd(&arrivals[p], 1u) == 0) return;  // the sibling's thread makes p
    __threadfence();                               // the sibling's record after the count
    const uint2 c = children[p];
    const NodeRecord s = load_record_coherent(nodes + (c.x == node ? c.y : c.x));
    for (int a = 0; a < 3; ++a) {
      r.lo[a] = fminf(r.lo[a], s.lo[a]);
      r.hi[a] = fmaxf(r.hi[a], s.hi[a]);
    }
    r.link = c.x;
    r.rope = lbvh::rope(last[p], n, after_split);
    store_record(nodes + p, r);
    node = p;
  }
}

// One thread a leaf: the walk from its rope (lbvh::walk), the leaves after it in sorted order
// whose boxes overlap its own; then the leaves left out of the walks after it, tested directly.
__global__ void walk_tree(const NodeRecord* nodes, const Aabb* boxes, uint32_t n, const uint32_t* left_out_count,
                          PairSink sink) {
  gpu::wait_for_previous_kernel();  // build_boxes' (launch_dependent)
  gpu::let_next_kernel_start();     // publish_count's one thread
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (k + 1 < n) {  // the last leaf has none after it
    const uint32_t first_leaf = lbvh::leaf_node(n, 0);
    const uint32_t left_out_from = n - *left_out_count;
    const NodeRecord own = load_record(nodes + first_leaf + k);
    const Aabb box = boxes[own.link];
    if (k < left_out_from)  // a left-out leaf's own box is empty: its walk would meet nothing
      lbvh::walk(
          own.rope, first_leaf, [&](uint32_t node) { return load_record(nodes + node); },
          [&](const NodeRecord& r) { return gpu::may_overlap(own, r); },
          [&](uint32_t, const NodeRecord& r) {
            if (gpu::surely_overlap(own, r) || overlaps(box, boxes[r.link])) push(canonical_pair(own.link, r.link));
          });
    for (uint32_t m = k + 1 > left_out_from ? k + 1 : left_out_from; m < n; ++m) {
      const uint32_t other = load_record(nodes + first_leaf + m).link;
      if (overlaps(box, boxes[other])) push(canonical_pair(own.link, other));
    }
  }
  push.flush();
}

class GpuLbvh final : public gpu::GpuBroadPhase {
 public:
  GpuLbvh(const StrategyOptions& options, bool large_apart)
      : GpuBroadPhase(options, /*sweep_axis=*/-1), large_apart_(large_apart) {}

 protected:
  /// Every buffer sized for the scene here, so that no frame allocates (a captured frame must not).
  void restart(uint32_t objects) override {
    const std::size_t n = std::max<uint32_t>(objects, 2);
    codes_.reserve(n);
    codes_alt_.reserve(n);
    ids_.reserve(n);
    ids_alt_.reserve(n);
    extent_.reserve(1);
    left_out_count_.reserve(1);
    children_.reserve(n - 1);
    parent_.reserve(2 * n - 1);
    last_.reserve(n - 1);
    after_split_.reserve(n - 1);
    arrivals_.reserve(n - 1);
    nodes_.reserve(2 * n - 1);
    COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, sort_temp_bytes_, codes_.data(), codes_alt_.data(),
                                                       ids_.data(), ids_alt_.data(), objects, 0, lbvh::kCodeBits,
                                                       stream_));
    sort_temp_.reserve(std::max<std::size_t>(sort_temp_bytes_, 1));
    sort_operations_.reset();
  }
  /// The extent without a plan (the box kernel's call zeroes it each frame, and the codes read it),
  /// with its size classes where the largest boxes stay out of the walks.
  gpu::ExtentTarget extent_target() override {
    gpu::ExtentTarget target{extent_.data()};
    target.large_apart = large_apart_;
    target.large = kLargeBoxPolicy;
    return target;
  }
  void order(const Aabb* boxes, uint32_t n) override {
    if (n < 2) return;  // no pair
    launch_dependent_per_item(n, morton_codes, boxes, n, extent_.data(), kLargeBoxPolicy, large_apart_, codes_.data(),
                              ids_.data(), left_out_count_.data());
    sort(n);
    launch_dependent_per_item(n - 1, build_nodes, codes_.data(), n, children_.data(), parent_.data(), last_.data(),
                              after_split_.data(), arrivals_.data());
    launch_dependent_per_item(n, build_boxes, boxes, ids_.data(), n, extent_.data(), children_.data(), parent_.data(),
                              last_.data(), after_split_.data(), left_out_count_.data(), arrivals_.data(),
                              nodes_.data());
  }
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n < 2) return;
    launch_dependent_per_item(n, walk_tree, nodes_.data(), boxes, n, left_out_count_.data(), sink);
  }

 private:
  /// Sorts codes_ and ids_ (n of them) by code, over the code's bits only.
  void sort(uint32_t n) {
    const auto queue_sort = [&] {
      COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(sort_temp_.data(), sort_temp_bytes_, codes_.data(),
                                                         codes_alt_.data(), ids_.data(), ids_alt_.data(), n, 0,
                                                         lbvh::kCodeBits, stream_));
    };
    // CUB decides how many kernels a sort takes; capturing one (without running it) counts them.
    if (!sort_operations_) sort_operations_ = gpu::count_operations(stream_, queue_sort);
    queue_sort();
    tally_.add(*sort_operations_);
    codes_.swap(codes_alt_);
    ids_.swap(ids_alt_);
  }

  gpu::DeviceBuffer<uint64_t> codes_, codes_alt_;
  gpu::DeviceBuffer<uint32_t> ids_, ids_alt_;
  const bool large_apart_;
  gpu::DeviceBuffer<gpu::ReducedExtent> extent_;
  gpu::DeviceBuffer<uint32_t> left_out_count_;  ///< the boxes left out of the walks this frame
  gpu::DeviceBuffer<unsigned char> sort_temp_;
  std::size_t sort_temp_bytes_ = 0;
  std::optional<std::size_t> sort_operations_;  ///< what one CUB sort queues, counted once by capture
  gpu::DeviceBuffer<uint2> children_;           ///< an internal node's two children
  gpu::DeviceBuffer<uint32_t> parent_;          ///< every node's but the root's
  gpu::DeviceBuffer<uint32_t> last_;            ///< an internal node's last leaf
  gpu::DeviceBuffer<uint32_t> after_split_;     ///< the right child of the node splitting after a leaf
  gpu::DeviceBuffer<uint32_t> arrivals_;        ///< children that reached an internal node in build_boxes
  gpu::DeviceBuffer<NodeRecord> nodes_;         ///< internal nodes, then leaves in sorted order
};

}  // namespace

Policy gpu_lbvh_policy() {
  return {{"large_boxes", {{"most", kLargeBoxPolicy.most}, {"least_narrowing", kLargeBoxPolicy.least_narrowing}}}};
}

std::unique_ptr<BroadPhase> make_gpu_lbvh(const StrategyOptions& options, const OptionValues& values) {
  gpu::require_device("gpu-lbvh");
  return std::make_unique<GpuLbvh>(options, large_boxes_apart(values));
}

}  // namespace collide
