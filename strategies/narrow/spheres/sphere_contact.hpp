#pragma once
// When two analytic spheres collide: their surfaces meet, |r1 - r2| <= |c1 - c2| <= r1 + r2
// (touching counts; one strictly inside the other does not collide).
#include "collide/hd.hpp"
#include "collide/vec.hpp"

namespace collide {

/// In double, on squared distances (no square root); rounding may flip pairs within it of touching.
COLLIDE_HD_INLINE bool spheres_meet_double(Vec3<double> c1, double r1, Vec3<double> c2, double r2) {
  const Vec3<double> d = c1 - c2;
  const double d2 = dot(d, d);
  const double sum = r1 + r2, difference = r1 - r2;
  return difference * difference <= d2 && d2 <= sum * sum;
}

}  // namespace collide
