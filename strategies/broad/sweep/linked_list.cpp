// broad `linked-list`: V-Collide's incremental sweep and prune. Each axis keeps a doubly linked list
// of box endpoints, sorted by insertion from the previous frame's order: with coherent motion few
// endpoints move and the sort is nearly linear. Every swap of one object's minimum with another's
// maximum starts or ends their overlap on that axis. Where one starts, the two boxes are tested on
// all three axes (their current values) and a pair that overlaps becomes a candidate; where one ends,
// the pair is a candidate no more. Only the candidates are kept, in an open-addressing set (Abseil's:
// a node-based one spends most of the baseline's time allocating): memory is O(N + candidates).
// V-Collide instead counted, for every pair overlapping on any axis, on how many: on a grid the
// objects of one slab all overlap on its axis, about N^(5/3)/2 pairs an axis for a few candidates.
#include <absl/container/flat_hash_set.h>
#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>

#include "strategies/cpu_strategies.hpp"

namespace collide {
namespace {

constexpr int32_t kNone = -1;

class LinkedListSweepAndPrune final : public BoxBroadPhase {
 public:
  using BoxBroadPhase::BoxBroadPhase;

 protected:
  void restart(std::size_t objects) override {
    objects_ = objects;
    initialized_ = false;
    candidates_.clear();
  }

  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    boxes_ = boxes;
    std::array<std::vector<int32_t>, 3> orders;
    for (int axis = 0; axis < 3; ++axis) {
      auto& list = lists_[axis];
      if (!initialized_) list.nodes.assign(2 * objects_, {});
      for (std::size_t i = 0; i < objects_; ++i) {
        list.nodes[2 * i].value = boxes[i].lo[axis];
        list.nodes[2 * i + 1].value = boxes[i].hi[axis];
      }
      if (initialized_) insertion_sort(list);
      else orders[axis] = link_sorted(list);
    }
    if (!initialized_) sweep_first_frame(orders);
    initialized_ = true;
    out.reserve(candidates_.size());
    for (uint64_t key : candidates_) out.push_back({uint32_t(key >> 32), uint32_t(key)});
  }

 private:
  // Node 2*i is object i's minimum, node 2*i+1 its maximum.
  struct Node {
    double value = 0;
    int32_t prev = kNone, next = kNone;
  };
  struct List {
    std::vector<Node> nodes;
    int32_t head = kNone;
  };

  static uint32_t object_of(int32_t node) { return uint32_t(node) >> 1; }
  static bool is_max(int32_t node) { return node & 1; }
  static uint64_t key(uint32_t a, uint32_t b) {
    const Pair p = canonical_pair(a, b);
    return (uint64_t(p.i) << 32) | p.j;
  }

  // Endpoint order: by value, and at equal values a minimum before a maximum, so that closed boxes
  // that only touch count as overlapping (as brute force's test does).
  static bool before(const List& list, int32_t a, int32_t b) {
    const double va = list.nodes[a].value, vb = list.nodes[b].value;
    return va < vb || (va == vb && !is_max(a) && is_max(b));
  }

  // A minimum passed a maximum on one axis: the two may now overlap on all three. Each pair's two
  // endpoints swap at most once a frame on each axis, so a pair that overlaps at the end of the
  // frame ends none of its axis overlaps in it: what is inserted here stays.
  void overlap_started(uint32_t a, uint32_t b) {
    if (overlaps(boxes_[a], boxes_[b])) candidates_.insert(key(a, b));
  }
  void overlap_ended(uint32_t a, uint32_t b) { candidates_.erase(key(a, b)); }

  // First frame: sort once and link; returns the order.
  std::vector<int32_t> link_sorted(List& list) {
    std::vector<int32_t> order(list.nodes.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return before(list, a, b); });
    list.head = order.empty() ? kNone : order.front();
    for (std::size_t k = 0; k < order.size(); ++k) {
      list.nodes[order[k]].prev = k ? order[k - 1] : kNone;
      list.nodes[order[k]].next = k + 1 < order.size() ? order[k + 1] : kNone;
    }
    return order;
  }

  // First frame: the candidates by one sweep with the set of open intervals, along the axis where
  // the fewest pairs overlap (each minimum meets as many as are open), every such pair tested whole.
  void sweep_first_frame(const std::array<std::vector<int32_t>, 3>& orders) {
    int best = 0;
    uint64_t fewest = UINT64_MAX;
    for (int axis = 0; axis < 3; ++axis) {
      uint64_t met = 0, open = 0;
      for (int32_t node : orders[axis]) {
        if (is_max(node)) --open;
        else met += open++;
      }
      if (met < fewest) fewest = met, best = axis;
    }
    std::vector<uint32_t> open;
    std::vector<std::size_t> slot(objects_);
    for (int32_t node : orders[best]) {
      const uint32_t object = object_of(node);
      if (!is_max(node)) {
        for (uint32_t other : open)
          if (overlaps(boxes_[other], boxes_[object])) candidates_.insert(key(other, object));
        slot[object] = open.size();
        open.push_back(object);
      } else {
        const std::size_t s = slot[object];
        open[s] = open.back();
        slot[open[s]] = s;
        open.pop_back();
      }
    }
  }

  // Each node moves back past the nodes that should follow it; each step is one adjacent swap, so
  // the overlap state of exactly that pair of objects changes when a minimum passes a maximum.
  void insertion_sort(List& list) {
    auto& nodes = list.nodes;
    for (int32_t node = list.head; node != kNone;) {
      const int32_t next = nodes[node].next;
      int32_t place = nodes[node].prev;
      if (place != kNone && before(list, node, place)) {
        while (place != kNone && before(list, node, place)) {
          if (object_of(place) != object_of(node) && is_max(place) != is_max(node)) {
            if (is_max(node)) overlap_ended(object_of(node), object_of(place));
            else overlap_started(object_of(node), object_of(place));
          }
          place = nodes[place].prev;
        }
        // Unlink the node, then relink it after `place` (at the head when none).
        const int32_t p = nodes[node].prev, n = nodes[node].next;
        nodes[p].next = n;
        if (n != kNone) nodes[n].prev = p;
        const int32_t after = place == kNone ? list.head : nodes[place].next;
        nodes[node].prev = place;
        nodes[node].next = after;
        nodes[after].prev = node;
        if (place == kNone) list.head = node;
        else nodes[place].next = node;
      }
      node = next;
    }
  }

  std::size_t objects_ = 0;
  bool initialized_ = false;
  std::array<List, 3> lists_;
  std::span<const Aabb> boxes_;               ///< this frame's
  absl::flat_hash_set<uint64_t> candidates_;  ///< pairs overlapping on all three axes
};

}  // namespace

std::unique_ptr<BroadPhase> make_linked_list(const StrategyOptions& options, const OptionValues&) {
  return std::make_unique<LinkedListSweepAndPrune>(options.bounds, options.keep_unmoved);
}

}  // namespace collide
