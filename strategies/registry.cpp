#include "registry.hpp"

#include "collide/error.hpp"
#include "cpu_strategies.hpp"

namespace collide {

const std::vector<BroadStrategy>& broad_strategies() {
  static const std::vector<BroadStrategy> table = {
      {"linked-list", Device::Cpu, "V-Collide's incremental sweep and prune over linked endpoint lists (the baseline)",
       make_linked_list},
      {"brute-force", Device::Cpu, "every pair of boxes (the reference)", make_brute_force},
      {"sort-sweep", Device::Cpu, "sort box minima on the axis of largest spread each frame, sweep", make_sort_sweep},
  };
  return table;
}

const std::vector<NarrowStrategy>& narrow_strategies() {
  static const std::vector<NarrowStrategy> table = {
      {"obb-tree", Device::Cpu, "RAPID's OBB trees, 15-axis box test, first contact", false, make_obb_tree},
      {"all-triangles", Device::Cpu, "every triangle pair (the reference)", true, make_all_triangles},
  };
  return table;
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
