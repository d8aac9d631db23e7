#pragma once
// The conservative mode's error bound (double). The triangles a narrow phase tests are b's moved
// into a's model frame through the relative pose, all in double; the oracle's are both meshes
// rounded into world coordinates. Mapped back into a's frame exactly (intersection is invariant
// under the invertible map a), the oracle's vertices lie within `displacement` of the tested
// ones on every coordinate; the SAT's own rounding (the shift to a's first vertex and the dot
// products, on coordinates up to `magnitude`) comes on top. Standard forward bounds: a sum of n
// products carries at most gamma(n) = n u / (1 - n u) of the sum of their magnitudes, u = 2^-53;
// the general inverse's error grows with the condition number. Every term is then doubled: the
// bound needs to hold, not to be tight.
#include <cfloat>

#include "collide/vec.hpp"

namespace collide {

COLLIDE_HD_INLINE double gamma_of(int n) {
  const double u = DBL_EPSILON / 2;
  return n * u / (1 - n * u);
}

COLLIDE_HD_INLINE double norm_inf(const Mat3<double>& m) {
  double most = 0;
  for (int r = 0; r < 3; ++r) {
    const double row = std::fabs(m.row[r].x) + std::fabs(m.row[r].y) + std::fabs(m.row[r].z);
    most = row > most ? row : most;
  }
  return most;
}

COLLIDE_HD_INLINE double norm_inf(Vec3<double> v) { return max_abs(v); }

/// How far a pair's tested geometry may be from the oracle's, in a's model frame: on every
/// coordinate, b's vertices are within `displacement` of where the oracle's world coordinates put
/// them (mapped back into a's frame), and every coordinate is at most `magnitude`.
struct PairErrorBound {
  double displacement;
  double magnitude;
};

/// For a pair with poses a and b (a's uniform scale `a_scale`, 0 when a is no similarity) and
/// meshes whose coordinates are at most `radius_a` and `radius_b` in absolute value.
COLLIDE_HD_INLINE PairErrorBound pair_error_bound(const Affine<double>& a, double a_scale, const Affine<double>& b,
                                                  double radius_a, double radius_b) {
  const Mat3<double> a_inverse = a_scale != 0 ? (1.0 / (a_scale * a_scale)) * transpose(a.linear) : inverse(a.linear);
  const double inv = norm_inf(a_inverse), la = norm_inf(a.linear), lb = norm_inf(b.linear);
  const double ta = norm_inf(a.translation), tb = norm_inf(b.translation);
  const double condition = inv * la;
  // World rounding of both meshes (L v + t: three products and three sums a coordinate).
  const double world = gamma_of(4) * (la * radius_a + ta + lb * radius_b + tb);
  // The relative pose (the inverse, its product with b, the translations' difference) and its
  // application to b's vertices.
  const double relative = gamma_of(16) * (condition + 1) * (lb * radius_b + ta + tb);
  // Coordinates in a's frame: a's mesh, and b's moved there.
  return {inv * (world + relative), radius_a + inv * (lb * radius_b + ta + tb)};
}

/// The slack for triangles_intersect_sat (per unit of axis 1-norm): the displacement, and the
/// SAT's shift (one rounding of a difference up to 2 magnitudes) and dot products (three products
/// and two sums, on both triangles' vertices).
COLLIDE_HD_INLINE double conservative_slack(const PairErrorBound& e) {
  const double own = gamma_of(1) * 2 * e.magnitude + gamma_of(3) * 2 * e.magnitude;
  return 2 * (2 * e.displacement + 2 * own);
}

COLLIDE_HD_INLINE double conservative_slack(const Affine<double>& a, double a_scale, const Affine<double>& b,
                                            double radius_a, double radius_b) {
  return conservative_slack(pair_error_bound(a, a_scale, b, radius_a, radius_b));
}

/// The slack for the same test computed in float: a's triangles, b's, and the relative pose
/// rounded to float (one rounding each), the pose applied in float (three products and three
/// sums), all on coordinates up to `magnitude`, come on top of the double displacement; then the
/// SAT's shift and dot products in float. Doubled, like the double one.
COLLIDE_HD_INLINE double conservative_slack_float(const PairErrorBound& e) {
  const double u = FLT_EPSILON / 2;
  const auto gamma_f = [u](int n) { return n * u / (1 - n * u); };
  const double displacement = e.displacement + gamma_f(8) * e.magnitude;
  const double own = gamma_f(1) * 2 * e.magnitude + gamma_f(3) * 2 * e.magnitude;
  return 2 * (2 * displacement + 2 * own);
}

/// How much to widen a's boxes (on each half extent) so that the OBB test never prunes a box pair
/// holding triangles the oracle sees touching. b's geometry is within sqrt(3) displacements of
/// the oracle's along any of a box's axes. The test's own rounding: its rotation entries (sums of
/// products of unit rotations, at most 1) are off by at most gamma(8) times 8, which RAPID's pad
/// of 1e-6 on their magnitudes absorbs on the radius side; on the distance side those errors
/// times the centres (up to 2 magnitudes), and the centres', distances' and radii's own rounding
/// (sums of a few products), stay below gamma(16) of 16 magnitudes. On top, 1e6 times gamma(8)
/// of 8 magnitudes (about 7e-9 of the coordinates) as a margin for what this accounting may have
/// missed: it costs no measurable pruning. Doubled: the bound needs to hold, not to be tight.
COLLIDE_HD_INLINE double box_slack(const PairErrorBound& e) {
  return 2 *
         (1.7320508075688772 * e.displacement + gamma_of(16) * 16 * e.magnitude + 1e6 * gamma_of(8) * 8 * e.magnitude);
}

}  // namespace collide
