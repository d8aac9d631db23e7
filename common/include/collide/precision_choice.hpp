#pragma once
// `--precision auto`: the cheapest precision whose error bound stays under the tolerance the user
// asks for, judged from the scene's extent before any frame is decided.
#include <limits>
#include <string>

#include "collide/precision.hpp"
#include "collide/scene.hpp"
#include "collide/scene_description.hpp"

namespace collide {

/// How large and how fine a scene is, in world units, over all its frames.
struct SceneExtent {
  double offset = 0;         ///< the largest absolute coordinate an object's origin reaches
  double object_radius = 0;  ///< the largest absolute coordinate of an object about its origin
  /// The shortest edge of positive length of any triangle, as posed (degenerate edges carry no
  /// feature size: the exact modes exist for them).
  double smallest_feature = std::numeric_limits<double>::infinity();
};

/// Every frame of a recorded run.
SceneExtent extent_of(const Replay& replay);
/// A scene to simulate, whose motion is not known in advance: origins bounded by the walls where
/// there are walls, else by the initial positions plus the farthest the velocities, gravity and
/// six standard deviations of the Brownian steps carry them in the scene's frames; fixed objects
/// where they are.
SceneExtent extent_of(const SceneDescription& scene);

/// A bound, in world units, on how far a float or double narrow phase's view of a pair can be
/// from the exact one: the conservative mode's derivation (collide/error_bound.hpp) for two
/// objects of the scene's largest radius whose boxes overlap, at its largest offset, with the
/// precision's unit roundoff for what is computed in it (meshes, relative pose applied, the
/// SAT) and double's for the poses. Gaps and overlaps narrower than this may be misjudged.
double decision_error_bound(Precision precision, const SceneExtent& extent);

struct PrecisionChoice {
  Precision precision;
  std::string why;  ///< one line: the bounds, the tolerance and what they decided
};

/// `tolerance`: the largest misjudged gap or overlap the user accepts, as a fraction of the
/// smallest feature. Float where its bound is within it, double where double's is, else the
/// exact answers (filtered). A strategy without the filtered mode (`has_filtered` false) gets
/// double, and the line says that double's bound exceeds the tolerance.
PrecisionChoice choose_precision(const SceneExtent& extent, double tolerance, bool has_filtered);

}  // namespace collide
