#pragma once
// The motion and the response of a simulated scene, one object or one pair at a time: the same
// source for the host's simulation and the device's (pipeline/device_motion.cu). With contraction
// off on both sides (CMakeLists.txt) the linear motion, the walls and the response round alike;
// the Brownian steps (log, cos) and the spin (sin, cos) use each side's maths library, whose
// results may differ in the last bit (CUDA's double log and cos are within 1 ulp of the true value).
#include <cmath>
#include <cstdint>

#include "collide/bounds.hpp"
#include "collide/hd.hpp"
#include "collide/random.hpp"
#include "collide/vec.hpp"

namespace collide {

struct ObjectState {
  uint32_t mesh = 0;
  /// Never moves (a floor, a terrain): no velocity, Brownian step, spin or wall reflection, and an
  /// infinite mass to the response. Its velocities are ignored.
  bool fixed = false;
  Vec3<double> position{0, 0, 0};
  Mat3<double> rotation = Mat3<double>::identity();
  double scale = 1;
  Vec3<double> velocity{0, 0, 0};          ///< per unit time
  Vec3<double> angular_velocity{0, 0, 0};  ///< radians per unit time, about the object's origin
};
// The flag sits in the mesh id's padding: the device stages states in whole 16-byte words, and a
// million states stay 160 MB.
static_assert(sizeof(ObjectState) == 160, "ObjectState grew: the device's staging and its memory depend on it");

/// What one time step of a scene's motion needs, flattened for a kernel's argument.
struct MotionStep {
  double dt = 1;
  double brownian_step_sigma = 0;  ///< standard deviation of a Brownian position step (0: none)
  uint64_t seed = 1;
  Vec3<double> gravity{0, 0, 0};  ///< a constant acceleration of every object that is not fixed
  bool walls = false;
  Aabb box{};  ///< the walls, where there are
};

/// The rotation by angle |w| dt about w (w nonzero): Rodrigues' formula, with Eigen's AngleAxis
/// ordering of the terms.
COLLIDE_HD_INLINE Mat3<double> spin_rotation(Vec3<double> w, double dt) {
  const double length = std::sqrt(dot(w, w));
  const Vec3<double> axis{w.x / length, w.y / length, w.z / length};
  const double angle = length * dt, s = std::sin(angle), c = std::cos(angle);
  const Vec3<double> sin_axis = s * axis, cos1_axis = (1.0 - c) * axis;
  Mat3<double> r;
  double t = cos1_axis.x * axis.y;
  r.row[0].y = t - sin_axis.z;
  r.row[1].x = t + sin_axis.z;
  t = cos1_axis.x * axis.z;
  r.row[0].z = t + sin_axis.y;
  r.row[2].x = t - sin_axis.y;
  t = cos1_axis.y * axis.z;
  r.row[1].z = t - sin_axis.x;
  r.row[2].y = t + sin_axis.x;
  r.row[0].x = cos1_axis.x * axis.x + c;
  r.row[1].y = cos1_axis.y * axis.y + c;
  r.row[2].z = cos1_axis.z * axis.z + c;
  return r;
}

/// Moves object `index` by one time step from `frame` to the next: gravity, linear motion, the
/// seeded Brownian step, rotation by the angular velocity, and reflection off the walls. A fixed
/// object stays as it is, bit for bit.
COLLIDE_HD_INLINE void advance_object(const MotionStep& step, ObjectState& o, uint64_t index, uint64_t frame) {
  if (o.fixed) return;
  // Gravity before the position (semi-implicit Euler): an object resting on another sinks into it
  // slowly and their contact persists; the position first would lift it off after each
  // reflection, and the contact would flicker.
  if (!is_zero(step.gravity)) o.velocity = o.velocity + step.dt * step.gravity;
  o.position = o.position + step.dt * o.velocity;
  if (step.brownian_step_sigma != 0) {
    // Six numbers per object per frame: three normals, two uniforms each.
    const uint64_t counter = 6 * frame;
    for (int k = 0; k < 3; ++k) o.position[k] += step.brownian_step_sigma * normal(step.seed, index, counter + 2 * k);
  }
  if (!is_zero(o.angular_velocity)) o.rotation = spin_rotation(o.angular_velocity, step.dt) * o.rotation;
  if (step.walls) {
    for (int k = 0; k < 3; ++k) {
      const double lo = step.box.lo[k], hi = step.box.hi[k];
      if (o.position[k] < lo) {
        o.position[k] = std::fmin(2 * lo - o.position[k], hi);
        o.velocity[k] = std::fabs(o.velocity[k]);
      } else if (o.position[k] > hi) {
        o.position[k] = std::fmax(2 * hi - o.position[k], lo);
        o.velocity[k] = -std::fabs(o.velocity[k]);
      }
    }
  }
}

/// The affine map of an object's state: rotation and scale about its origin, then the position.
COLLIDE_HD_INLINE Affine<double> state_affine(const ObjectState& o) { return {o.scale * o.rotation, o.position}; }

/// The elastic response to a colliding pair a, b whose centroids are ca and cb: where they
/// approach, equal masses exchange their velocity components along the line of centroids; where
/// one of them is fixed (an infinite mass, its velocity taken as zero), the other's component is
/// reflected. a gains `delta` and b loses it, but a fixed object takes nothing (takes_impulses).
/// False (nothing to exchange) where they separate, the centroids coincide or both are fixed.
COLLIDE_HD_INLINE bool elastic_exchange(const ObjectState& a, const ObjectState& b, Vec3<double> ca, Vec3<double> cb,
                                        Vec3<double>& delta) {
  if (a.fixed && b.fixed) return false;
  const Vec3<double> axis = cb - ca;
  const double length2 = dot(axis, axis);
  if (length2 == 0) return false;  // coincident centroids: no line to exchange along
  const Vec3<double> n = (1.0 / std::sqrt(length2)) * axis;
  const Vec3<double> still{0, 0, 0};
  const double closing = dot((b.fixed ? still : b.velocity) - (a.fixed ? still : a.velocity), n);
  if (closing >= 0) return false;  // already separating
  // The moving object of a fixed pair leaves at the speed it came, along the line: twice the
  // equal masses' change.
  delta = ((a.fixed || b.fixed) ? 2.0 * closing : closing) * n;
  return true;
}

/// Whether the response changes an object's velocity: a fixed object takes no impulse.
COLLIDE_HD_INLINE bool takes_impulses(const ObjectState& o) { return !o.fixed; }

}  // namespace collide
