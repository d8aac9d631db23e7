#pragma once
// When two capsules (or spheres: segments of zero length) collide: their surfaces meet, that is the
// segments come within the radii's sum and neither capsule lies strictly inside the other (both
// ends of the inner segment nearer the outer one than the radii's difference: a point's distance to
// a segment is convex, so its largest over a segment is at an end). Host and device share it.
#include "collide/hd.hpp"
#include "collide/segment_distance.hpp"

namespace collide {

/// A capsule (or a sphere: a == b) in some frame: its segment's ends and its radius.
struct WorldCapsule {
  Vec3<double> a, b;
  double radius;
};

/// Whether every point of `inner` lies strictly inside `outer`.
COLLIDE_HD_INLINE bool capsule_strictly_inside(const WorldCapsule& inner, const WorldCapsule& outer) {
  const double room = outer.radius - inner.radius;
  if (!(room > 0)) return false;
  return point_segment_distance2(inner.a, outer.a, outer.b) < room * room &&
         point_segment_distance2(inner.b, outer.a, outer.b) < room * room;
}

/// In double, on squared distances; rounding may flip pairs within it of touching.
COLLIDE_HD_INLINE bool capsules_meet_double(const WorldCapsule& p, const WorldCapsule& q) {
  const double sum = p.radius + q.radius;
  return segment_segment_distance2(p.a, p.b, q.a, q.b) <= sum * sum && !capsule_strictly_inside(p, q) &&
         !capsule_strictly_inside(q, p);
}

}  // namespace collide
