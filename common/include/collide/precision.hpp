#pragma once
#include <optional>
#include <string_view>

namespace collide {

/// The arithmetic the narrow phase computes in; the broad phase always works in double.
/// `Exact` decides every triangle pair with exact predicates on the double world coordinates
/// (CGAL, on the CPU): the oracle the other precisions are measured against. `Conservative`
/// computes in double with every separation widened by a rigorous error bound, so it never
/// misses a pair the oracle sees (only false positives). `Filtered` gives the oracle's answers:
/// the conservative test decides what it can prove apart, the exact predicates the rest.
enum class Precision { Float, Double, Exact, Conservative, Filtered };

inline std::string_view to_string(Precision p) {
  switch (p) {
    case Precision::Float: return "float";
    case Precision::Double: return "double";
    case Precision::Exact: return "exact";
    case Precision::Conservative: return "conservative";
    case Precision::Filtered: return "filtered";
  }
  return "?";
}

/// Where float and double compute a pair: in the first object's model frame, the other moved
/// there through the relative pose (RAPID's way, the default), or both in world coordinates
/// (rounded from double to the precision, as a user storing world vertices would have them).
enum class Frame { Object, World };

inline std::string_view to_string(Frame f) { return f == Frame::Object ? "object" : "world"; }

inline std::optional<Precision> parse_precision(std::string_view s) {
  for (Precision p :
       {Precision::Float, Precision::Double, Precision::Exact, Precision::Conservative, Precision::Filtered})
    if (s == to_string(p)) return p;
  return std::nullopt;
}

}  // namespace collide
