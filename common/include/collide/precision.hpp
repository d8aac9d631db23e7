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

inline std::optional<Precision> parse_precision(std::string_view s) {
  for (Precision p : {Precision::Float, Precision::Double, Precision::Exact, Precision::Conservative, Precision::Filtered})
    if (s == to_string(p)) return p;
  return std::nullopt;
}

}  // namespace collide
