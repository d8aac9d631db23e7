#include <algorithm>
#include <bit>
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
  if (is_binary_pose_file(path)) {
    std::size_t declared = 0;
    std::vector<Pose> poses = read_binary_poses(path, declared);
    if (declared != objects)
      throw InputError(path + ": the file's header says " + std::to_string(declared) + " objects, not " +
                       std::to_string(objects));
    return poses;
  }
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

namespace {

void write_block(std::ofstream& out, const Mesh& mesh) {
  out << mesh.size() << "\n";
  for (const auto& t : mesh) {
    out << "\n";
    for (const auto& v : t.v) out << v.x << ' ' << v.y << ' ' << v.z << "\n";
  }
  out << "\n";
}

}  // namespace

void write_vcollide_meshes(const std::string& path, const std::vector<Mesh>& blocks) {
  std::ofstream out = open_for_writing(path);
  for (const Mesh& mesh : blocks) write_block(out, mesh);
  finish(out, path);
}

void write_vcollide_meshes(const std::string& path, const SceneGeometry& geometry) {
  std::ofstream out = open_for_writing(path);
  const auto& ids = geometry.object_mesh;
  const bool shared = std::all_of(ids.begin(), ids.end(), [&](uint32_t m) { return m == ids.front(); });
  if (shared && !ids.empty()) write_block(out, geometry.meshes[ids.front()]);
  else
    for (uint32_t m : ids) write_block(out, geometry.meshes[m]);
  finish(out, path);
}

namespace {

static_assert(std::endian::native == std::endian::little, "the binary pose file is little-endian, as is this host");
constexpr std::size_t kBinaryPoseHeader = 32, kDoublesAPose = 12;

void write_binary_header(std::ofstream& out, uint64_t objects, uint64_t frames) {
  const uint32_t doubles = kDoublesAPose, reserved = 0;
  out.write(kBinaryPoseMagic, 8);
  out.write(reinterpret_cast<const char*>(&objects), 8);
  out.write(reinterpret_cast<const char*>(&frames), 8);
  out.write(reinterpret_cast<const char*>(&doubles), 4);
  out.write(reinterpret_cast<const char*>(&reserved), 4);
}

}  // namespace

bool names_binary_pose_file(const std::string& path) {
  return path.size() > 6 && path.compare(path.size() - 6, 6, ".poses") == 0;
}

bool is_binary_pose_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char magic[8] = {};
  return in.read(magic, 8) && std::memcmp(magic, kBinaryPoseMagic, 8) == 0;
}

namespace {

struct BinaryPoseHeader {
  uint64_t objects = 0, frames = 0;
};

// The header, checked against the file's size (left open after it for the poses).
BinaryPoseHeader read_header(std::ifstream& in, const std::string& path) {
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  const auto size = uint64_t(in.tellg());
  const uint64_t pose_bytes = kDoublesAPose * 8;
  in.seekg(0);
  char header[kBinaryPoseHeader];
  if (size < kBinaryPoseHeader || !in.read(header, kBinaryPoseHeader) || std::memcmp(header, kBinaryPoseMagic, 8))
    throw InputError(path + ": not a binary pose file (it starts with the 32-byte header, \"CLDPOSE1\" first)");
  uint64_t count = 0, frames = 0;
  uint32_t doubles = 0, reserved = 0;
  std::memcpy(&count, header + 8, 8);
  std::memcpy(&frames, header + 16, 8);
  std::memcpy(&doubles, header + 24, 4);
  std::memcpy(&reserved, header + 28, 4);
  if (reserved != 0) throw InputError(path + ": header's last word is " + std::to_string(reserved) + "; it must be 0");
  if (doubles != kDoublesAPose)
    throw InputError(path + ": header says " + std::to_string(doubles) + " doubles a pose; this format has 12");
  if (count == 0 || count >= (uint64_t(1) << 32))
    throw InputError(path + ": header says " + std::to_string(count) + " objects; expected 1 to 2^32 - 1");
  if (frames == 0) throw InputError(path + ": header says 0 frames");
  // The declared size checked against the file's before anything is allocated.
  const uint64_t most = (size - kBinaryPoseHeader) / pose_bytes / count;
  if (frames > most)
    throw InputError(path + ": header says " + std::to_string(frames) + " frames of " + std::to_string(count) +
                     " objects; its " + std::to_string(size) + " bytes hold " + std::to_string(most));
  if (kBinaryPoseHeader + frames * count * pose_bytes != size)
    throw InputError(path + ": header says " + std::to_string(frames) + " frames of " + std::to_string(count) +
                     " objects (" + std::to_string(kBinaryPoseHeader + frames * count * pose_bytes) +
                     " bytes), but the file has " + std::to_string(size) + " bytes");
  return {count, frames};
}

}  // namespace

std::size_t read_binary_poses_header(const std::string& path, std::size_t& objects) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const BinaryPoseHeader h = read_header(in, path);
  objects = std::size_t(h.objects);
  return std::size_t(h.frames);
}

std::vector<Pose> read_binary_poses(const std::string& path, std::size_t& objects) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const BinaryPoseHeader h = read_header(in, path);
  const uint64_t count = h.objects, frames = h.frames;
  objects = std::size_t(count);
  std::vector<Pose> poses;
  poses.reserve(std::size_t(frames * count));
  std::vector<double> frame(std::size_t(count) * kDoublesAPose);
  for (uint64_t f = 0; f < frames; ++f) {
    if (!in.read(reinterpret_cast<char*>(frame.data()), std::streamsize(frame.size() * 8)))
      throw InputError(path + ": frame " + std::to_string(f) + " cannot be read");
    for (uint64_t i = 0; i < count; ++i) {
      double m[16] = {};
      std::memcpy(m, frame.data() + i * kDoublesAPose, kDoublesAPose * 8);
      m[15] = 1;
      std::string why;
      auto pose = make_pose(m, why);
      if (!pose) throw InputError(path + ": frame " + std::to_string(f) + " object " + std::to_string(i) + ": " + why);
      poses.push_back(*pose);
    }
  }
  return poses;
}

PoseFileWriter::PoseFileWriter(const std::string& path, std::size_t objects)
    : path_(path), binary_(names_binary_pose_file(path)), objects_(objects) {
  if (binary_) {
    out_.open(path, std::ios::binary);
    if (!out_) throw InputError(path + ": cannot write: " + std::strerror(errno));
    write_binary_header(out_, objects, 0);  // the frames once they are known (close)
  } else {
    out_ = open_for_writing(path);
  }
}

void PoseFileWriter::write(std::span<const Pose> poses) {
  for (const Pose& pose : poses) {
    double m[16];
    pose_matrix(pose, m);
    if (binary_) out_.write(reinterpret_cast<const char*>(m), kDoublesAPose * 8);
    else
      for (double v : m) out_ << v << "\n";
  }
  poses_ += poses.size();
}

void PoseFileWriter::close() {
  if (binary_) {
    if (objects_ == 0 || poses_ % objects_ != 0)
      throw InputError(path_ + ": " + std::to_string(poses_) + " poses is not a whole number of frames of " +
                       std::to_string(objects_) + " objects");
    out_.seekp(0);
    write_binary_header(out_, objects_, poses_ / objects_);
  }
  finish(out_, path_);
}

void write_vcollide_poses(const std::string& path, const std::vector<Pose>& poses, std::size_t objects) {
  PoseFileWriter out(path, objects);
  out.write(poses);
  out.close();
}

}  // namespace collide
