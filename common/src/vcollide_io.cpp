#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"

namespace collide {
namespace {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(path + ": read error");
  return buffer.str();
}

// Whitespace-separated tokens with their line numbers, for error messages that point at the text.
class Tokens {
 public:
  explicit Tokens(std::string path) : path_(std::move(path)), text_(read_file(path_)) {}

  bool at_end() {
    skip_space();
    return pos_ == text_.size();
  }

  std::size_t line() const { return line_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": " + what);
  }

  double number(const char* what) {
    const std::string_view token = next(what);
    const std::string_view digits = unsigned_part(token);
    double value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " '" + std::string(token) + "' is out of range");
    if (ec != std::errc() || end != digits.data() + digits.size())
      fail("expected " + std::string(what) + ", got '" + std::string(token) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is '" + std::string(token) + "', not a finite number");
    return value;
  }

  long long integer(const char* what) {
    const std::string_view token = next(what);
    const std::string_view digits = unsigned_part(token);
    long long value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec != std::errc() || end != digits.data() + digits.size())
      fail("expected " + std::string(what) + " (an integer), got '" + std::string(token) + "'");
    return value;
  }

 private:
  // from_chars takes no leading '+', which text written by printf-style tools may carry.
  static std::string_view unsigned_part(std::string_view token) {
    return token.size() > 1 && token[0] == '+' && token[1] != '-' ? token.substr(1) : token;
  }

  void skip_space() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view next(const char* what) {
    skip_space();
    if (pos_ == text_.size())
      throw InputError(path_ + ":" + std::to_string(last_token_line_) + ": file ends early after this line: expected " +
                       std::string(what));
    const std::size_t start = pos_;
    last_token_line_ = line_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    return std::string_view(text_).substr(start, pos_ - start);
  }

  std::string path_;
  std::string text_;
  std::size_t pos_ = 0;
  std::size_t line_ = 1;
  std::size_t last_token_line_ = 1;
};

}  // namespace

std::vector<Mesh> read_vcollide_meshes(const std::string& path) {
  Tokens tokens(path);
  std::vector<Mesh> blocks;
  // Counts far beyond any mesh are typos or binary data, and would exhaust memory before failing.
  constexpr long long kMaxTriangles = 1LL << 31;
  while (!tokens.at_end()) {
    const long long count = tokens.integer("a triangle count");
    if (count <= 0 || count > kMaxTriangles)
      tokens.fail("mesh block " + std::to_string(blocks.size()) + " has triangle count " + std::to_string(count) +
                  "; it must be positive");
    Mesh& mesh = blocks.emplace_back();
    mesh.resize(std::size_t(count));
    for (auto& t : mesh)
      for (auto& v : t.v)
        for (int k = 0; k < 3; ++k) v[k] = tokens.number("a vertex coordinate");
  }
  if (blocks.empty()) throw InputError(path + ": no mesh block (expected a triangle count and its vertices)");
  return blocks;
}

std::vector<Pose> read_vcollide_poses(const std::string& path, std::size_t objects) {
  if (objects == 0) throw InputError(path + ": the object count must be positive");
  Tokens tokens(path);
  std::vector<Pose> poses;
  std::size_t numbers = 0;
  while (!tokens.at_end()) {
    const std::size_t frame = poses.size() / objects, object = poses.size() % objects;
    double m[16];
    std::size_t first_line = 0;
    for (int k = 0; k < 16; ++k) {
      if (tokens.at_end()) {
        throw InputError(path + ": " + std::to_string(numbers) + " numbers is not a whole number of frames of " +
                         std::to_string(objects) + " objects (" + std::to_string(16 * objects) +
                         " numbers a frame): frame " + std::to_string(frame) + " object " + std::to_string(object) +
                         " is cut short");
      }
      m[k] = tokens.number("a matrix entry");
      if (k == 0) first_line = tokens.line();
      ++numbers;
    }
    std::string why;
    auto pose = make_pose(m, why);
    if (!pose)
      throw InputError(path + ":" + std::to_string(first_line) + ": frame " + std::to_string(frame) + " object " +
                       std::to_string(object) + ": " + why);
    poses.push_back(*pose);
  }
  if (poses.empty()) throw InputError(path + ": no frames (expected 16 numbers per object per frame)");
  if (poses.size() % objects != 0)
    throw InputError(path + ": " + std::to_string(numbers) + " numbers is not a whole number of frames of " +
                     std::to_string(objects) + " objects (" + std::to_string(16 * objects) + " numbers a frame)");
  return poses;
}

Replay load_vcollide(const std::string& mesh_path, const std::string& trans_path, std::size_t objects) {
  // Object ids are 32-bit throughout (pairs, device arrays).
  if (objects >= (std::size_t(1) << 32))
    throw InputError(trans_path + ": " + std::to_string(objects) + " objects is more than the 2^32 - 1 supported");
  Replay replay;
  replay.geometry.meshes = read_vcollide_meshes(mesh_path);
  const std::size_t blocks = replay.geometry.meshes.size();
  if (blocks != 1 && blocks != objects)
    throw InputError(mesh_path + ": " + std::to_string(blocks) + " mesh blocks for " + std::to_string(objects) +
                     " objects; expected 1 (instanced by every object) or " + std::to_string(objects));
  replay.geometry.object_mesh.resize(objects);
  for (std::size_t i = 0; i < objects; ++i) replay.geometry.object_mesh[i] = blocks == 1 ? 0 : uint32_t(i);
  replay.poses = read_vcollide_poses(trans_path, objects);
  return replay;
}

namespace {

std::ofstream open_for_writing(const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write: " + std::strerror(errno));
  out << std::setprecision(17);
  return out;
}

void finish(std::ofstream& out, const std::string& path) {
  out.close();
  if (!out) throw InputError(path + ": write failed");
}

}  // namespace

std::vector<Mesh> vcollide_blocks(const SceneGeometry& geometry) {
  bool shared = true;
  for (uint32_t m : geometry.object_mesh) shared = shared && m == geometry.object_mesh.front();
  if (shared && !geometry.object_mesh.empty()) return {geometry.meshes[geometry.object_mesh.front()]};
  std::vector<Mesh> blocks;
  for (uint32_t m : geometry.object_mesh) blocks.push_back(geometry.meshes[m]);
  return blocks;
}

void write_vcollide_meshes(const std::string& path, const std::vector<Mesh>& blocks) {
  std::ofstream out = open_for_writing(path);
  for (const Mesh& mesh : blocks) {
    out << mesh.size() << "\n";
    for (const auto& t : mesh) {
      out << "\n";
      for (const auto& v : t.v) out << v.x << ' ' << v.y << ' ' << v.z << "\n";
    }
    out << "\n";
  }
  finish(out, path);
}

void write_vcollide_poses(const std::string& path, const std::vector<Pose>& poses) {
  std::ofstream out = open_for_writing(path);
  for (const Pose& pose : poses) {
    double m[16];
    pose_matrix(pose, m);
    for (double v : m) out << v << "\n";
  }
  finish(out, path);
}

}  // namespace collide
