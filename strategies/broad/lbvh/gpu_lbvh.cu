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

// Each object's code from its box centre on a grid of 2^21 cells an axis over the frame's extent;
// ids in object order (the sort's values).
__global__ void morton_codes(const Aabb* boxes, uint32_t n, const gpu::ReducedExtent* extent, uint64_t* codes,
                             uint32_t* ids) {
  gpu::wait_for_previous_kernel();  // the box kernel's (launch_dependent)
  gpu::let_next_kernel_start();
  const uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
  if (i >= n) return;
  const FrameExtent e = gpu::decode(*extent);
  const Aabb b = boxes[i];
  uint32_t cell[3];
  for (int k = 0; k < 3; ++k)
    cell[k] = lbvh::grid_cell(0.5 * (b.lo[k] + b.hi[k]), e.lo[k], lbvh::grid_scale(e.lo[k], e.hi[k]));
  codes[i] = lbvh::morton_code(cell[0], cell[1], cell[2]);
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

// One thread a leaf (sorted position k): the leaf's record, then up the tree. A thread that
// arrives at a node first leaves it to its sibling's thread; the second makes the node's record
// from its own box and the sibling's, and goes on up. Each record is written before the fence and
// the atomic that let its reader past, and read past L1 after them.
__global__ void build_boxes(const Aabb* boxes, const uint32_t* ids, uint32_t n, const gpu::ReducedExtent* extent,
                            const uint2* children, const uint32_t* parent, const uint32_t* last,
                            const uint32_t* after_split, uint32_t* arrivals, NodeRecord* nodes) {
  gpu::wait_for_previous_kernel();  // build_nodes' (launch_dependent)
  gpu::let_next_kernel_start();
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  if (k >= n) return;
  double origin[3];
  frame_origin(*extent, origin);
  const uint32_t id = ids[k];
  uint32_t node = lbvh::leaf_node(n, k);
  NodeRecord r = leaf_record(boxes[id], origin, id, lbvh::rope(k, n, after_split));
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
// whose boxes overlap its own.
__global__ void walk_tree(const NodeRecord* nodes, const Aabb* boxes, uint32_t n, PairSink sink) {
  gpu::wait_for_previous_kernel();  // build_boxes' (launch_dependent)
  gpu::let_next_kernel_start();     // publish_count's one thread
  const uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
  gpu::WarpBatchedPush<> push(sink);
  if (k + 1 < n) {  // the last leaf has none after it
    const uint32_t first_leaf = lbvh::leaf_node(n, 0);
    const NodeRecord own = load_record(nodes + first_leaf + k);
    const Aabb box = boxes[own.link];
    lbvh::walk(
        own.rope, first_leaf, [&](uint32_t node) { return load_record(nodes + node); },
        [&](const NodeRecord& r) { return gpu::may_overlap(own, r); },
        [&](uint32_t, const NodeRecord& r) {
          if (gpu::surely_overlap(own, r) || overlaps(box, boxes[r.link])) push(canonical_pair(own.link, r.link));
        });
  }
  push.flush();
}

class GpuLbvh final : public gpu::GpuBroadPhase {
 public:
  using GpuBroadPhase::GpuBroadPhase;

 protected:
  /// Every buffer sized for the scene here, so that no frame allocates (a captured frame must not).
  void restart(uint32_t objects) override {
    const std::size_t n = std::max<uint32_t>(objects, 2);
    codes_.reserve(n);
    codes_alt_.reserve(n);
    ids_.reserve(n);
    ids_alt_.reserve(n);
    extent_.reserve(1);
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
  /// The extent without a plan: the box kernel's call zeroes it each frame, and the codes read it.
  gpu::ExtentTarget extent_target() override { return {extent_.data()}; }
  void order(const Aabb* boxes, uint32_t n) override {
    if (n < 2) return;  // no pair
    launch_dependent_per_item(n, morton_codes, boxes, n, extent_.data(), codes_.data(), ids_.data());
    sort(n);
    launch_dependent_per_item(n - 1, build_nodes, codes_.data(), n, children_.data(), parent_.data(), last_.data(),
                              after_split_.data(), arrivals_.data());
    launch_dependent_per_item(n, build_boxes, boxes, ids_.data(), n, extent_.data(), children_.data(), parent_.data(),
                              last_.data(), after_split_.data(), arrivals_.data(), nodes_.data());
  }
  void emit(const Aabb* boxes, uint32_t n, PairSink sink) override {
    if (n < 2) return;
    launch_dependent_per_item(n, walk_tree, nodes_.data(), boxes, n, sink);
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
  gpu::DeviceBuffer<gpu::ReducedExtent> extent_;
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

std::unique_ptr<BroadPhase> make_gpu_lbvh(const StrategyOptions& options, const OptionValues&) {
  gpu::require_device("gpu-lbvh");
  return std::make_unique<GpuLbvh>(options, /*sweep_axis=*/-1);
}

}  // namespace collide
