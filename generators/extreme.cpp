#include "extreme.hpp"

#include <cmath>

#include "collide/error.hpp"
#include "collide/pose.hpp"
#include "meshes.hpp"

namespace collide {
namespace {

Pose at(Vec3<double> t, double scale = 1) { return make_similarity_pose(Mat3<double>::identity(), scale, t); }

std::string power_of_two(int k) { return "2^" + std::to_string(k); }

// A square pyramid with its apex at the origin and its base square at x = 1, |y|, |z| <= 0.5.
Mesh pyramid() {
  const Vec3<double> apex{0, 0, 0}, b[4] = {{1, -0.5, -0.5}, {1, 0.5, -0.5}, {1, 0.5, 0.5}, {1, -0.5, 0.5}};
  Mesh m;
  for (int k = 0; k < 4; ++k) m.push_back({{apex, b[k], b[(k + 1) % 4]}});
  m.push_back({{b[0], b[2], b[1]}});
  m.push_back({{b[0], b[3], b[2]}});
  return m;
}

// The square [-1, 1]^2 in the plane z = 0, two triangles.
Mesh square() { return {{{{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}}}, {{{-1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}}}; }

class Builder {
 public:
  void add(const std::string& family, const std::string& name, Mesh a, Mesh b, Pose pa, Pose pb,
           std::optional<bool> collide) {
    ExtremeScene s;
    s.family = family;
    s.name = family + "-" + name;
    s.replay.geometry.meshes = {std::move(a), std::move(b)};
    s.replay.geometry.object_mesh = {0, 1};
    s.replay.poses = {pa, pb};
    s.collide = collide;
    scenes.push_back(std::move(s));
  }
  std::vector<ExtremeScene> scenes;
};

// A rotation about the axis (1, 2, 3) by 0.7 radians: irrational entries, so every coordinate of
// a rotated copy rounds.
Mat3<double> awkward_rotation() {
  const double n = std::sqrt(14.0), x = 1 / n, y = 2 / n, z = 3 / n, c = std::cos(0.7), s = std::sin(0.7), t = 1 - c;
  return {{{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
           {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
           {t * x * z - s * y, t * y * z + s * x, t * z * z + c}}};
}

Pose rotated(const Mat3<double>& r, const Pose& p) {
  return make_similarity_pose(r * ((1.0 / p.scale) * p.affine.linear), p.scale, r * p.affine.translation);
}

std::vector<ExtremeScene> build() {
  Builder b;
  const Mesh cube = make_cube(1.0);
  // Far from the origin: touching faces, and gaps that double can still hold at that offset.
  for (double offset : {1e3, 1e6, 1e9}) {
    const std::string o = offset == 1e3 ? "1e3" : offset == 1e6 ? "1e6" : "1e9";
    b.add("far", o + "-touching", cube, cube, at({offset, offset, offset}), at({offset + 2, offset, offset}), true);
    for (int k : {-10, -20, -30, -40}) {
      const double gap = std::ldexp(1.0, k);
      if ((offset + 2 + gap) - (offset + 2) != gap) continue;  // not representable there
      b.add("far", o + "-gap-" + power_of_two(k), cube, cube, at({offset, offset, offset}),
            at({offset + 2 + gap, offset, offset}), false);
    }
  }
  // Tiny and huge objects (scales 2^-20 to 2^20, about 1e-6 to 1e6): touching, and a gap of 2^-20 of their size.
  for (int k : {-20, -10, 10, 20}) {
    const double s = std::ldexp(1.0, k);
    b.add("scale", power_of_two(k) + "-touching", cube, cube, at({0, 0, 0}, s), at({2 * s, 0, 0}, s), true);
    b.add("scale", power_of_two(k) + "-gap-2^-20", cube, cube, at({0, 0, 0}, s), at({2 * s + s * 0x1p-20, 0, 0}, s),
          false);
  }
  // Near-touching faces at the origin: gaps from about 1e-3 to 1e-15 of the size.
  for (int k : {-10, -20, -30, -40, -50})
    b.add("gap", power_of_two(k), cube, cube, at({0, 0, 0}), at({2 + std::ldexp(1.0, k), 0, 0}), false);
  // Exact touching.
  b.add("touching", "face-on-face", cube, cube, at({0, 0, 0}), at({2, 0.5, 0.25}), true);
  b.add("touching", "edge-on-edge", cube, cube, at({0, 0, 0}), at({2, 2, 0.5}), true);
  b.add("touching", "vertex-on-vertex", cube, cube, at({0, 0, 0}), at({2, 2, 2}), true);
  b.add("touching", "vertex-on-face", cube, pyramid(), at({0, 0, 0}), at({1, 0.25, -0.5}), true);
  b.add("touching", "vertex-off-face-2^-30", cube, pyramid(), at({0, 0, 0}), at({1 + 0x1p-30, 0.25, -0.5}), false);
  // Coplanar faces.
  b.add("coplanar", "overlapping", square(), square(), at({0, 0, 0}), at({1, 0.5, 0}), true);
  b.add("coplanar", "edge-touching", square(), square(), at({0, 0, 0}), at({2, 0, 0}), true);
  b.add("coplanar", "separate", square(), square(), at({0, 0, 0}), at({2.5, 0, 0}), false);
  b.add("coplanar", "parallel-2^-30-apart", square(), square(), at({0, 0, 0}), at({0.5, 0.5, 0x1p-30}), false);
  // Degenerate triangles: a zero-area needle, a point, two repeated vertices.
  const Mesh needle = {{{{-2, 0, 0}, {0, 0, 0}, {2, 0, 0}}}};
  const Mesh point = {{{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}}}};
  const Mesh repeated = {{{{0, 0, 0}, {0, 0, 0}, {2.5, 0, 0}}}};
  b.add("degenerate", "needle-through", cube, needle, at({0, 0, 0}), at({0, 0.5, 0.25}), true);
  b.add("degenerate", "needle-beside", cube, needle, at({0, 0, 0}), at({0, 1.5, 0}), false);
  b.add("degenerate", "point-on-face", cube, point, at({0, 0, 0}), at({1, 0, 0.5}), true);
  b.add("degenerate", "point-off-face-2^-20", cube, point, at({0, 0, 0}), at({1 + 0x1p-20, 0, 0.5}), false);
  b.add("degenerate", "repeated-vertex-through", cube, repeated, at({0, 0, 0}), at({0.5, 0.25, 0}), true);
  // Slivers: 2^21 long, 2^-20 wide (aspect 2^41).
  const Mesh sliver = {{{{-0x1p20, 0, 0}, {0x1p20, 0, 0}, {0, 0x1p-20, 0}}}};
  b.add("sliver", "through", cube, sliver, at({0, 0, 0}), at({0, 0.5, 0.5}), true);
  b.add("sliver", "above-2^-20", cube, sliver, at({0, 0, 0}), at({0, 0, 1 + 0x1p-20}), false);
  // Nested: no surface contact, so not a collision (as V-Collide and RAPID).
  b.add("nested", "cube-in-cube", cube, cube, at({0, 0, 0}, 4), at({0.5, -0.5, 1}), false);
  // Rotated copies of the scenes at the origin: every coordinate rounds, so the oracle decides.
  const Mat3<double> r = awkward_rotation();
  const std::size_t plain = b.scenes.size();
  for (std::size_t k = 0; k < plain; ++k) {
    const ExtremeScene& s = b.scenes[k];
    if (s.family == "far" || s.family == "scale") continue;
    b.add("rotated", s.name, s.replay.geometry.meshes[0], s.replay.geometry.meshes[1], rotated(r, s.replay.poses[0]),
          rotated(r, s.replay.poses[1]), std::nullopt);
  }
  return std::move(b.scenes);
}

}  // namespace

const std::vector<ExtremeScene>& extreme_scenes() {
  static const std::vector<ExtremeScene> scenes = build();
  return scenes;
}

const ExtremeScene& find_extreme_scene(const std::string& name) {
  for (const ExtremeScene& s : extreme_scenes())
    if (s.name == name) return s;
  std::string known;
  for (const ExtremeScene& s : extreme_scenes()) known += (known.empty() ? "" : ", ") + s.name;
  throw UnsupportedError("unknown extreme scene '" + name + "' (known: " + known + ")");
}

}  // namespace collide
