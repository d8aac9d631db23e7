// broad `linked-list`: V-Collide's incremental sweep and prune. Each axis keeps a doubly linked list
// of box endpoints, sorted by insertion from the previous frame's order: with coherent motion few
// endpoints move and the sort is nearly linear. Every swap of one object's minimum with another's
// maximum starts or ends their overlap on that axis; a pair is a candidate while it overlaps on all
// three. Overlap counts live in a sparse map keyed by pair, never an N x N matrix; an open-addressing
// map (Abseil's), since a node-based one spends most of the baseline's time allocating.
#include <absl/container/flat_hash_map.h>
#include <absl/container/flat_hash_set.h>
#include <algorithm>
#include <array>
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
    axis_overlaps_.clear();
    candidates_.clear();
  }

  void pairs_from_boxes(std::span<const Aabb> boxes, std::vector<Pair>& out) override {
    for (int axis = 0; axis < 3; ++axis) {
      auto& list = lists_[axis];
      if (!initialized_) list.nodes.assign(2 * objects_, {});
      for (std::size_t i = 0; i < objects_; ++i) {
        list.nodes[2 * i].value = boxes[i].lo[axis];
        list.nodes[2 * i + 1].value = boxes[i].hi[axis];
      }
      if (initialized_) {
        insertion_sort(list);
      } else {
        build(list);
      }
    }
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

  void add_overlap(uint32_t a, uint32_t b) {
    const uint64_t k = key(a, b);
    if (++axis_overlaps_[k] == 3) candidates_.insert(k);
  }

  void remove_overlap(uint32_t a, uint32_t b) {
    const uint64_t k = key(a, b);
    auto it = axis_overlaps_.find(k);
    if (it->second-- == 3) candidates_.erase(k);
    if (it->second == 0) axis_overlaps_.erase(it);
  }

  // First frame: sort once, link, and count overlaps by sweeping with the set of open intervals.
  void build(List& list) {
    std::vector<int32_t> order(list.nodes.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) { return before(list, a, b); });
    list.head = order.empty() ? kNone : order.front();
    for (std::size_t k = 0; k < order.size(); ++k) {
      list.nodes[order[k]].prev = k ? order[k - 1] : kNone;
      list.nodes[order[k]].next = k + 1 < order.size() ? order[k + 1] : kNone;
    }
    std::vector<uint32_t> open;
    std::vector<std::size_t> slot(objects_);
    for (int32_t node : order) {
      const uint32_t object = object_of(node);
      if (!is_max(node)) {
        for (uint32_t other : open) add_overlap(other, object);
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
            if (is_max(node)) remove_overlap(object_of(node), object_of(place));
            else add_overlap(object_of(node), object_of(place));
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
  absl::flat_hash_map<uint64_t, uint8_t> axis_overlaps_;  ///< pairs overlapping on 1 to 3 axes
  absl::flat_hash_set<uint64_t> candidates_;              ///< pairs overlapping on all three
};

}  // namespace

std::unique_ptr<BroadPhase> make_linked_list(const StrategyOptions& options, const OptionValues&) {
  return std::make_unique<LinkedListSweepAndPrune>(options.bounds, options.keep_unmoved);
}

}  // namespace collide
