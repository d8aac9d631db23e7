#pragma once
#include <optional>
#include <string_view>

namespace collide {

/// The arithmetic the narrow phase computes in; the broad phase always works in double.
enum class Precision { Float, Double };

inline std::string_view to_string(Precision p) { return p == Precision::Float ? "float" : "double"; }

inline std::optional<Precision> parse_precision(std::string_view s) {
  if (s == "float") return Precision::Float;
  if (s == "double") return Precision::Double;
  return std::nullopt;
}

}  // namespace collide
