#pragma once
// A scene to simulate: meshes, objects with initial state, motion and response. Read from and
// written to the JSON scene format (docs/usage.md, "File formats").
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "collide/bounds.hpp"
#include "collide/motion.hpp"
#include "collide/scene.hpp"

namespace collide {

enum class MotionModel { Linear, Brownian };
enum class ResponseModel { None, Elastic };

struct SceneDescription {
  std::vector<nlohmann::json> mesh_specs;  ///< as given: {"generator": ...} or {"file": ...}
  std::vector<Mesh> meshes;                ///< the meshes the specs resolved to
  std::vector<ObjectState> objects;
  std::size_t frames = 100;
  double dt = 1;
  MotionModel motion = MotionModel::Linear;
  double brownian_sigma = 0;      ///< standard deviation of each position step, per sqrt(unit time)
  Vec3<double> gravity{0, 0, 0};  ///< acceleration of every object that is not fixed, per unit time squared
  uint64_t seed = 1;
  ResponseModel response = ResponseModel::None;
  std::optional<Aabb> walls;  ///< object origins reflect off these planes

  /// The meshes, objects and, where a spec declares one, each mesh's analytic shape.
  SceneGeometry geometry() const;
  /// The scene's time step as the shared motion code takes it.
  MotionStep motion_step() const;
};

/// Turns a mesh spec into a mesh; `base_dir` resolves relative file names.
using MeshResolver =
    std::function<Mesh(const nlohmann::json& spec, const std::string& where, const std::string& base_dir)>;

/// The most frames a scene may declare: more runs for days, and a recorded replay would not fit.
inline constexpr std::size_t kMaxSceneFrames = 10'000'000;

/// Reads a JSON scene; every error names the file and the JSON path of the offending value (and
/// the line, where the text itself is wrong). A key given twice, a number beyond a double and
/// nesting deeper than any scene are errors. Running out of memory throws ResourceError naming
/// the file and the stage, the partial document freed without allocating.
SceneDescription read_scene_json(const std::string& path, const MeshResolver& resolve);
SceneDescription parse_scene_json(const nlohmann::json& doc, const std::string& source, const std::string& base_dir,
                                  const MeshResolver& resolve);
nlohmann::json scene_to_json(const SceneDescription& scene);
void write_scene_json(const std::string& path, const SceneDescription& scene);

/// A mesh spec's analytic shape: {"generator": "sphere", "radius": r, "shape": "sphere"} is an
/// exact sphere of radius r about the origin, {"generator": "cube", "half_side": h, "shape": "box"}
/// a box, {"generator": "capsule", "radius": r, "half_length": h, "shape": "capsule"} a capsule
/// about the y axis, "shape": "convex" on any mesh a convex polytope (its polytope left for
/// complete_shape); no "shape" (or "mesh") is a Mesh. Throws InputError naming `where` for another
/// value, a shape on another generator, or a bad size.
AnalyticShape analytic_shape_of_spec(const nlohmann::json& spec, const std::string& where);

/// A convex shape's polytope, built from its mesh; throws InputError naming `where` where the mesh
/// is not convex (convex_polytope_of_mesh says why). Other kinds are left as they are.
void complete_shape(AnalyticShape& shape, const Mesh& mesh, const std::string& where);

/// A capsule's size as a capsule generator's spec gives it: "radius" (positive) and "half_length"
/// (not negative; 0 is a sphere), both required; throws InputError naming `where` and the member.
struct CapsuleSize {
  double radius = 0, half_length = 0;
};
CapsuleSize capsule_size_of_spec(const nlohmann::json& spec, const std::string& where);

/// A value as an error message quotes it: its JSON text, cut after a few dozen characters without
/// serializing the rest.
std::string json_excerpt(const nlohmann::json& j);

/// JSON reading helpers that throw InputError naming `where`.
double json_number(const nlohmann::json& j, const std::string& where);
Vec3<double> json_vec3(const nlohmann::json& j, const std::string& where);
/// Refuses a key of `object` that is not among `known` (a misspelt key would else be ignored, its
/// default taken in silence), naming it and the known ones.
void require_known_keys(const nlohmann::json& object, std::initializer_list<const char*> known,
                        const std::string& where);

}  // namespace collide
