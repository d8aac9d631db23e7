#include <Eigen/Geometry>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "collide/convex.hpp"
#include "collide/error.hpp"
#include "collide/scene_description.hpp"
#include "text_file.hpp"

namespace collide {

using nlohmann::json;

SceneGeometry SceneDescription::geometry() const {
  SceneGeometry g;
  g.meshes = meshes;
  for (const ObjectState& o : objects) g.object_mesh.push_back(o.mesh);
  if (mesh_specs.size() == meshes.size()) {
    for (std::size_t m = 0; m < meshes.size(); ++m) {
      const std::string where = "meshes[" + std::to_string(m) + "]";
      g.shapes.push_back(analytic_shape_of_spec(mesh_specs[m], where));
      complete_shape(g.shapes.back(), meshes[m], where);
    }
    // Only meshes: no shapes, as before the shapes existed.
    if (std::all_of(g.shapes.begin(), g.shapes.end(),
                    [](const AnalyticShape& s) { return s.kind == AnalyticShape::Kind::Mesh; }))
      g.shapes.clear();
  }
  return g;
}

AnalyticShape analytic_shape_of_spec(const json& spec, const std::string& where) {
  auto shape = spec.find("shape");
  if (shape == spec.end()) return {};
  if (!shape->is_string())
    throw InputError(where + ".shape: expected \"sphere\", \"box\", \"capsule\", \"convex\" or \"mesh\", got " +
                     json_excerpt(*shape));
  const std::string kind = shape->get<std::string>();
  if (kind == "mesh") return {};
  if (kind == "convex") {
    AnalyticShape out;  // any mesh that is convex; complete_shape checks it and builds the polytope
    out.kind = AnalyticShape::Kind::Convex;
    return out;
  }
  if (kind != "sphere" && kind != "box" && kind != "capsule")
    throw InputError(where + ".shape: '" + excerpt(kind) + "' is not a shape (sphere, box, capsule, convex, mesh)");
  // Each shape needs the generator whose mesh it is: the mesh stays the shape's tessellation.
  const char* needs = kind == "sphere" ? "sphere" : (kind == "box" ? "cube" : "capsule");
  auto generator = spec.find("generator");
  if (generator == spec.end() || *generator != needs)
    throw InputError(where + ".shape: \"" + kind + "\" needs the " + needs + " generator (\"generator\": \"" + needs +
                     "\")");
  AnalyticShape out;
  if (kind == "sphere") {
    double radius = 1;
    if (auto r = spec.find("radius"); r != spec.end()) radius = json_number(*r, where + ".radius");
    if (!(radius > 0)) throw InputError(where + ".radius: must be a positive number");
    out.kind = AnalyticShape::Kind::Sphere;
    out.radius = radius;
  } else if (kind == "box") {
    double half = 1;
    if (auto h = spec.find("half_side"); h != spec.end()) half = json_number(*h, where + ".half_side");
    if (!(half > 0)) throw InputError(where + ".half_side: must be a positive number");
    out.kind = AnalyticShape::Kind::Box;
    out.half = {half, half, half};
  } else {
    const CapsuleSize size = capsule_size_of_spec(spec, where);
    out.kind = AnalyticShape::Kind::Capsule;
    out.radius = size.radius;
    out.half_length = size.half_length;
  }
  return out;
}

void complete_shape(AnalyticShape& shape, const Mesh& mesh, const std::string& where) {
  if (shape.kind != AnalyticShape::Kind::Convex || shape.polytope) return;
  std::string why;
  std::optional<ConvexPolytope> polytope = convex_polytope_of_mesh(mesh, why);
  if (!polytope) throw InputError(where + ".shape: \"convex\", but the mesh is not a convex polytope: " + why);
  shape.polytope = std::make_shared<const ConvexPolytope>(std::move(*polytope));
}

CapsuleSize capsule_size_of_spec(const json& spec, const std::string& where) {
  CapsuleSize size;
  auto radius = spec.find("radius");
  if (radius == spec.end()) throw InputError(where + ": a capsule needs \"radius\"");
  size.radius = json_number(*radius, where + ".radius");
  if (!(size.radius > 0)) throw InputError(where + ".radius: must be a positive number");
  auto half_length = spec.find("half_length");
  if (half_length == spec.end()) throw InputError(where + ": a capsule needs \"half_length\" (0: a sphere)");
  size.half_length = json_number(*half_length, where + ".half_length");
  if (!(size.half_length >= 0)) throw InputError(where + ".half_length: must not be negative");
  return size;
}

MotionStep SceneDescription::motion_step() const {
  MotionStep step;
  step.dt = dt;
  step.brownian_step_sigma = motion == MotionModel::Brownian ? brownian_sigma * std::sqrt(dt) : 0.0;
  step.seed = seed;
  step.gravity = gravity;
  step.walls = walls.has_value();
  if (walls) step.box = *walls;
  return step;
}

double json_number(const json& j, const std::string& where) {
  if (!j.is_number()) throw InputError(where + ": expected a number, got " + json_excerpt(j));
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(where + ": not a finite number");
  return v;
}

Vec3<double> json_vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    throw InputError(where + ": expected an array of 3 numbers, got " + json_excerpt(j));
  return {json_number(j[0], where + "[0]"), json_number(j[1], where + "[1]"), json_number(j[2], where + "[2]")};
}

void require_known_keys(const json& object, std::initializer_list<const char*> known, const std::string& where) {
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::any_of(known.begin(), known.end(), [&](const char* k) { return it.key() == k; })) continue;
    std::string names;
    for (const char* k : known) names += std::string(names.empty() ? "" : ", ") + k;
    throw InputError(where + ": unknown key '" + excerpt(it.key()) + "' (known here: " + names + ")");
  }
}

namespace {

// Serializes until about `most` characters are out, so that a huge value costs no more than that.
void dump_bounded(const json& j, std::string& out, std::size_t most) {
  if (out.size() > most) return;
  if (j.is_array() || j.is_object()) {
    out += j.is_array() ? '[' : '{';
    bool first = true;
    for (auto it = j.begin(); it != j.end() && out.size() <= most; ++it) {
      out += first ? "" : ", ";
      first = false;
      if (j.is_object())
        out += json(excerpt(it.key(), most)).dump(-1, ' ', false, json::error_handler_t::replace) + ": ";
      dump_bounded(*it, out, most);
    }
    out += j.is_array() ? ']' : '}';
  } else if (j.is_string()) {
    out += json(excerpt(j.get_ref<const std::string&>(), most)).dump(-1, ' ', false, json::error_handler_t::replace);
  } else {
    out += j.dump();
  }
}

}  // namespace

std::string json_excerpt(const json& j) {
  constexpr std::size_t kMost = 60;
  std::string out;
  dump_bounded(j, out, kMost);
  return excerpt(out, kMost);
}

namespace {

const json* member(const json& object, const char* key) {
  auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

std::string json_string(const json& j, const std::string& where) {
  if (!j.is_string()) throw InputError(where + ": expected a string, got " + json_excerpt(j));
  return j.get<std::string>();
}

bool json_bool(const json& j, const std::string& where) {
  if (!j.is_boolean()) throw InputError(where + ": expected true or false, got " + json_excerpt(j));
  return j.get<bool>();
}

uint64_t json_count(const json& j, const std::string& where) {
  if (!j.is_number_integer() || j.get<long long>() < 0)
    throw InputError(where + ": expected a non-negative integer, got " + json_excerpt(j));
  return j.get<uint64_t>();
}

// A rotation given as rows, a unit quaternion [w, x, y, z], or an axis and an angle in radians.
Mat3<double> json_rotation(const json& object, const std::string& where) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  if (const json* rows = member(object, "rotation")) {
    if (!rows->is_array() || rows->size() != 3) throw InputError(where + ".rotation: expected 3 rows of 3 numbers");
    for (int i = 0; i < 3; ++i) {
      const Vec3<double> row = json_vec3((*rows)[i], where + ".rotation[" + std::to_string(i) + "]");
      r.row(i) << row.x, row.y, row.z;
    }
    if (!(r.transpose() * r).isIdentity(1e-6) || r.determinant() < 0)
      throw InputError(where + ".rotation: not a rotation matrix (rows must be orthonormal, determinant +1)");
  } else if (const json* q = member(object, "quaternion")) {
    if (!q->is_array() || q->size() != 4) throw InputError(where + ".quaternion: expected [w, x, y, z]");
    Eigen::Quaterniond quat(
        json_number((*q)[0], where + ".quaternion[0]"), json_number((*q)[1], where + ".quaternion[1]"),
        json_number((*q)[2], where + ".quaternion[2]"), json_number((*q)[3], where + ".quaternion[3]"));
    // Its norm must be a double too: four 1e300s would normalize to nothing, read as the identity.
    if (!std::isfinite(quat.norm()))
      throw InputError(where + ".quaternion: its norm overflows a double (expected a unit quaternion)");
    if (quat.norm() == 0) throw InputError(where + ".quaternion: zero quaternion");
    r = quat.normalized().toRotationMatrix();
  } else if (const json* aa = member(object, "axis_angle")) {
    if (!aa->is_array() || aa->size() != 4) throw InputError(where + ".axis_angle: expected [x, y, z, radians]");
    Eigen::Vector3d axis(json_number((*aa)[0], where + ".axis_angle[0]"),
                         json_number((*aa)[1], where + ".axis_angle[1]"),
                         json_number((*aa)[2], where + ".axis_angle[2]"));
    if (!std::isfinite(axis.norm())) throw InputError(where + ".axis_angle: the axis's length overflows a double");
    if (axis.norm() == 0) throw InputError(where + ".axis_angle: zero axis");
    r = Eigen::AngleAxisd(json_number((*aa)[3], where + ".axis_angle[3]"), axis.normalized()).toRotationMatrix();
  }
  Mat3<double> m;
  for (int i = 0; i < 3; ++i) m.row[i] = {r(i, 0), r(i, 1), r(i, 2)};
  return m;
}

}  // namespace

SceneDescription parse_scene_json(const json& doc, const std::string& source, const std::string& base_dir,
                                  const MeshResolver& resolve) {
  if (!doc.is_object()) throw InputError(source + ": expected a JSON object at the top level");
  require_known_keys(
      doc, {"format", "version", "frames", "dt", "seed", "motion", "response", "gravity", "walls", "meshes", "objects"},
      source);
  if (const json* format = member(doc, "format"); format && *format != "collide-scene")
    throw InputError(source + ": format: expected \"collide-scene\", got " + json_excerpt(*format));
  if (const json* version = member(doc, "version"); version && *version != 1)
    throw InputError(source + ": version: this collide reads version 1, got " + json_excerpt(*version));
  SceneDescription scene;
  if (const json* f = member(doc, "frames")) scene.frames = json_count(*f, source + ": frames");
  if (scene.frames == 0) throw InputError(source + ": frames: must be at least 1");
  if (scene.frames > kMaxSceneFrames)
    throw InputError(source + ": frames: " + std::to_string(scene.frames) + " is more than the " +
                     std::to_string(kMaxSceneFrames) + " a scene may run");
  if (const json* dt = member(doc, "dt")) scene.dt = json_number(*dt, source + ": dt");
  if (!(scene.dt > 0)) throw InputError(source + ": dt: must be positive");
  if (const json* seed = member(doc, "seed")) scene.seed = json_count(*seed, source + ": seed");

  if (const json* motion = member(doc, "motion")) {
    const std::string where = source + ": motion";
    if (!motion->is_object()) throw InputError(where + ": expected an object like {\"model\": \"linear\"}");
    require_known_keys(*motion, {"model", "sigma"}, where);
    const std::string model = json_string(motion->value("model", json("linear")), where + ".model");
    if (model == "linear") {
      scene.motion = MotionModel::Linear;
    } else if (model == "brownian") {
      scene.motion = MotionModel::Brownian;
      const json* sigma = member(*motion, "sigma");
      if (!sigma) throw InputError(where + ": a brownian motion needs \"sigma\"");
      scene.brownian_sigma = json_number(*sigma, where + ".sigma");
      if (scene.brownian_sigma < 0) throw InputError(where + ".sigma: must not be negative");
    } else {
      throw InputError(where + ".model: '" + excerpt(model) + "' is not a motion model (linear, brownian)");
    }
  }
  if (const json* response = member(doc, "response")) {
    const std::string r = json_string(*response, source + ": response");
    if (r == "none") scene.response = ResponseModel::None;
    else if (r == "elastic") scene.response = ResponseModel::Elastic;
    else throw InputError(source + ": response: '" + excerpt(r) + "' is not a response model (none, elastic)");
  }
  if (const json* g = member(doc, "gravity")) scene.gravity = json_vec3(*g, source + ": gravity");
  if (const json* walls = member(doc, "walls")) {
    if (!walls->is_object()) throw InputError(source + ": walls: expected {\"min\": [x,y,z], \"max\": [x,y,z]}");
    require_known_keys(*walls, {"min", "max"}, source + ": walls");
    const json* lo = member(*walls, "min");
    const json* hi = member(*walls, "max");
    if (!lo || !hi) throw InputError(source + ": walls: needs both \"min\" and \"max\"");
    Aabb box{json_vec3(*lo, source + ": walls.min"), json_vec3(*hi, source + ": walls.max")};
    for (int k = 0; k < 3; ++k)
      if (!(box.lo[k] < box.hi[k])) throw InputError(source + ": walls: min must be below max on every axis");
    scene.walls = box;
  }

  const json* meshes = member(doc, "meshes");
  if (!meshes || !meshes->is_array() || meshes->empty())
    throw InputError(source + ": meshes: expected a non-empty array");
  for (std::size_t m = 0; m < meshes->size(); ++m) {
    const std::string where = source + ": meshes[" + std::to_string(m) + "]";
    if (!(*meshes)[m].is_object()) throw InputError(where + ": expected an object");
    scene.mesh_specs.push_back((*meshes)[m]);
    scene.meshes.push_back(resolve((*meshes)[m], where, base_dir));
    if (scene.meshes.back().empty()) throw InputError(where + ": the mesh has no triangles");
    // A bad "shape", or a "convex" mesh that is not, fails here, naming the file.
    AnalyticShape shape = analytic_shape_of_spec((*meshes)[m], where);
    complete_shape(shape, scene.meshes.back(), where);
  }

  const json* objects = member(doc, "objects");
  if (!objects || !objects->is_array() || objects->empty())
    throw InputError(source + ": objects: expected a non-empty array");
  scene.objects.reserve(objects->size());
  for (std::size_t i = 0; i < objects->size(); ++i) {
    const std::string where = source + ": objects[" + std::to_string(i) + "]";
    const json& o = (*objects)[i];
    if (!o.is_object()) throw InputError(where + ": expected an object");
    require_known_keys(
        o,
        {"mesh", "position", "rotation", "quaternion", "axis_angle", "scale", "velocity", "angular_velocity", "fixed"},
        where);
    if (int(o.contains("rotation")) + int(o.contains("quaternion")) + int(o.contains("axis_angle")) > 1)
      throw InputError(where + ": give one of \"rotation\", \"quaternion\" and \"axis_angle\", not several");
    ObjectState state;
    if (const json* mesh = member(o, "mesh")) {
      const uint64_t id = json_count(*mesh, where + ".mesh");
      if (id >= scene.meshes.size())
        throw InputError(where + ".mesh: mesh id " + std::to_string(id) + " is out of range (" +
                         std::to_string(scene.meshes.size()) + " meshes)");
      state.mesh = uint32_t(id);
    }
    if (const json* p = member(o, "position")) state.position = json_vec3(*p, where + ".position");
    state.rotation = json_rotation(o, where);
    if (const json* s = member(o, "scale")) state.scale = json_number(*s, where + ".scale");
    if (!(state.scale > 0)) throw InputError(where + ".scale: must be positive");
    if (const json* v = member(o, "velocity")) state.velocity = json_vec3(*v, where + ".velocity");
    if (const json* w = member(o, "angular_velocity"))
      state.angular_velocity = json_vec3(*w, where + ".angular_velocity");
    if (const json* fixed = member(o, "fixed")) state.fixed = json_bool(*fixed, where + ".fixed");
    scene.objects.push_back(state);
  }
  return scene;
}

namespace {

// Deeper than any scene: bounds the recursion of what walks a document (teardown, dump_bounded).
constexpr std::size_t kMaxJsonDepth = 64;

// nlohmann's DOM parser, with what it lets pass refused: a key given twice (it keeps the last),
// a number beyond a double (it throws without the file), nesting without bound. Errors carry the
// JSON path of the value where they arose.
class DocumentBuilder final : public nlohmann::json_sax<json> {
 public:
  explicit DocumentBuilder(json& root) : root_(root) {}

  bool null() override { return put(nullptr) != nullptr; }
  bool boolean(bool v) override { return put(v) != nullptr; }
  bool number_integer(number_integer_t v) override { return put(v) != nullptr; }
  bool number_unsigned(number_unsigned_t v) override { return put(v) != nullptr; }
  bool number_float(number_float_t v, const string_t&) override { return put(v) != nullptr; }
  bool string(string_t& v) override { return put(std::move(v)) != nullptr; }
  bool binary(binary_t&) override { return refuse("binary data is no JSON text"); }
  bool start_object(std::size_t) override { return open(json::object()); }
  bool start_array(std::size_t) override { return open(json::array()); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& key) override {
    open_.back().key = nullptr;  // an error names the object, not its previous key
    auto [it, fresh] = open_.back().value->get_ref<json::object_t&>().emplace(std::move(key), nullptr);
    if (!fresh) return refuse("key '" + excerpt(it->first) + "' appears twice");
    open_.back().key = &it->first;
    open_.back().slot = &it->second;
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::detail::exception& e) override {
    position_ = position;
    if (e.id == 406) {  // a number nlohmann reads as infinite
      error_ = where() + "number '" + excerpt(last_token) + "' is out of range of a double";
    } else {
      // "[json.exception.parse_error.101] parse error at line 1, column 5: <what>": the what.
      std::string what = e.what();
      if (const std::size_t column = what.find("column "); column != std::string::npos)
        if (const std::size_t colon = what.find(": ", column); colon != std::string::npos) what.erase(0, colon + 2);
      error_ = "not valid JSON: " + excerpt(what, 120);
    }
    return false;
  }

  /// Why the parse stopped, and where in the text (npos where the text is fine, the value not).
  const std::string& error() const { return error_; }
  std::size_t position() const { return position_; }

 private:
  struct Open {
    json* value;
    const std::string* key = nullptr;  ///< an object's key being filled
    json* slot = nullptr;              ///< its value
  };

  json* put(json&& v) {
    if (open_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Open& top = open_.back();
    if (top.value->is_array()) {
      auto& array = top.value->get_ref<json::array_t&>();
      array.push_back(std::move(v));
      return &array.back();
    }
    *top.slot = std::move(v);
    return top.slot;
  }
  bool open(json&& container) {
    if (open_.size() >= kMaxJsonDepth) return refuse("nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
    open_.push_back({put(std::move(container))});
    return true;
  }
  bool close() {
    open_.pop_back();
    return true;
  }
  bool refuse(const std::string& why) {
    error_ = where() + why;
    return false;
  }
  // The JSON path of the value being read, as parse_scene_json's errors name values.
  std::string where() const {
    std::string path;
    for (std::size_t k = 0; k < open_.size(); ++k) {
      const Open& o = open_[k];
      if (o.value->is_array()) {
        const std::size_t n = o.value->size();
        // A container still open is its parent's last element; the value being read comes next.
        path += '[';
        path += std::to_string(k + 1 < open_.size() ? n - 1 : n);
        path += ']';
      } else if (o.key) {
        if (!path.empty()) path += '.';
        path += excerpt(*o.key);
      }
    }
    return path.empty() ? std::string() : excerpt(path, 120) + ": ";
  }

  json& root_;
  std::vector<Open> open_;
  std::string error_;
  std::size_t position_ = std::string::npos;
};

// Destroys a document leaves first, so that nothing allocates: nlohmann's destructor moves a
// container's values into a vector first, which throws where memory ran out, and aborts there.
void teardown(json& j) noexcept {
  if (j.is_array()) {
    auto& array = j.get_ref<json::array_t&>();
    while (!array.empty()) {
      teardown(array.back());
      array.pop_back();
    }
  } else if (j.is_object()) {
    auto& object = j.get_ref<json::object_t&>();
    while (!object.empty()) {
      teardown(object.begin()->second);
      object.erase(object.begin());
    }
  }
}

struct TornDown {
  json& doc;
  ~TornDown() { teardown(doc); }
};

void parse_json_text(const std::string& text, const std::string& path, json& doc) {
  DocumentBuilder builder(doc);
  if (json::sax_parse(text, &builder)) return;
  std::string at;
  if (builder.position() != std::string::npos) {
    const std::size_t end = std::min(builder.position(), text.size());
    const std::size_t line = 1 + std::size_t(std::count(text.begin(), text.begin() + std::ptrdiff_t(end), '\n'));
    at = ':';
    at += std::to_string(line);
  }
  throw InputError(path + at + ": " + builder.error());
}

}  // namespace

SceneDescription read_scene_json(const std::string& path, const MeshResolver& resolve) {
  json doc;
  const TornDown torn_down{doc};
  const char* stage = "reading its text";
  try {
    const std::string text = detail::read_text_file(path, {});
    stage = "parsing its JSON";
    parse_json_text(text, path, doc);
    stage = "reading the scene";
    const std::string base = std::filesystem::path(path).parent_path().string();
    return parse_scene_json(doc, path, base, resolve);
  } catch (const std::bad_alloc&) {
    teardown(doc);  // frees the memory the message needs
    throw ResourceError(path + ": out of memory " + stage);
  }
}

json scene_to_json(const SceneDescription& scene) {
  auto vec = [](Vec3<double> v) { return json::array({v.x, v.y, v.z}); };
  json doc;
  doc["format"] = "collide-scene";
  doc["version"] = 1;
  doc["frames"] = scene.frames;
  doc["dt"] = scene.dt;
  doc["seed"] = scene.seed;
  doc["motion"] = scene.motion == MotionModel::Linear ? json{{"model", "linear"}}
                                                      : json{{"model", "brownian"}, {"sigma", scene.brownian_sigma}};
  doc["response"] = scene.response == ResponseModel::Elastic ? "elastic" : "none";
  if (!is_zero(scene.gravity)) doc["gravity"] = vec(scene.gravity);
  if (scene.walls) doc["walls"] = {{"min", vec(scene.walls->lo)}, {"max", vec(scene.walls->hi)}};
  doc["meshes"] = scene.mesh_specs;
  json objects = json::array();
  for (const ObjectState& o : scene.objects) {
    json j{{"mesh", o.mesh}, {"position", vec(o.position)}};
    if (!(o.rotation.row[0] == Vec3<double>{1, 0, 0} && o.rotation.row[1] == Vec3<double>{0, 1, 0} &&
          o.rotation.row[2] == Vec3<double>{0, 0, 1}))
      j["rotation"] = {vec(o.rotation.row[0]), vec(o.rotation.row[1]), vec(o.rotation.row[2])};
    if (o.scale != 1) j["scale"] = o.scale;
    if (!is_zero(o.velocity)) j["velocity"] = vec(o.velocity);
    if (!is_zero(o.angular_velocity)) j["angular_velocity"] = vec(o.angular_velocity);
    if (o.fixed) j["fixed"] = true;
    objects.push_back(std::move(j));
  }
  doc["objects"] = std::move(objects);
  return doc;
}

void write_scene_json(const std::string& path, const SceneDescription& scene) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
  out << scene_to_json(scene).dump(1) << "\n";
  out.close();
  if (!out) throw InputError(path + ": write failed");
}

}  // namespace collide
