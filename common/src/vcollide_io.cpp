#include <algorithm>
#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "text_file.hpp"

namespace collide {
namespace {

// No number is this long: a longer token is garbage, and the read stops there.
constexpr std::size_t kMaxToken = 1024;
// The least text a number takes: one digit and the whitespace after it.
constexpr std::size_t kMinNumberBytes = 2;

// Whitespace-separated tokens with their line numbers, for error messages that point at the text.
class Tokens {
 public:
  explicit Tokens(std::string path)
      : path_(std::move(path)), text_(detail::read_text_file(path_, {.max_token = kMaxToken})) {}

  bool at_end() {
    skip_space();
    return pos_ == text_.size();
  }

  std::size_t line() const { return line_; }
  /// Bytes not yet read: what any count declared at this point must fit in.
  std::size_t remaining() const { return text_.size() - pos_; }
  const std::string& path() const { return path_; }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(line_) + ": " + what);
  }

  double number(const char* what) {
    const std::string_view token = next(what);
    const std::string_view digits = unsigned_part(token);
    double value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec == std::errc::result_out_of_range) fail(std::string(what) + " '" + excerpt(token) + "' is out of range");
    if (ec != std::errc() || end != digits.data() + digits.size())
      fail("expected " + std::string(what) + ", got '" + excerpt(token) + "'");
    if (!std::isfinite(value)) fail(std::string(what) + " is '" + excerpt(token) + "', not a finite number");
    return value;
  }

  long long integer(const char* what) {
    const std::string_view token = next(what);
    const std::string_view digits = unsigned_part(token);
    long long value = 0;
    const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
    if (ec != std::errc() || end != digits.data() + digits.size())
      fail("expected " + std::string(what) + " (an integer), got '" + excerpt(token) + "'");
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

// A pose in text is 16 numbers.
constexpr std::size_t kMinPoseBytes = 16 * kMinNumberBytes;
// The motion of a layout is continuous where its objects move less than this part of the scene's
// extent a frame; a stated count is refused where its step is this many times the layout's. A
// stated count of one frame has no step: it is refused only where the layout's is far smaller
// (objects placed in a row would otherwise read as one object moving).
constexpr double kContinuousStep = 0.25, kWorseStep = 1.25, kContinuousAgainstOneFrame = 0.02;

// A text transform file too small for one frame of `objects` (or `frames` of them) fails before
// their poses are allocated. A pipe or a device has no size, and is checked as it is read.
void check_pose_file_size(const std::string& path, std::size_t objects, std::size_t frames) {
  const std::size_t size = detail::regular_file_size(path);
  if (size == 0) return;
  const std::size_t most = (size + 1) / kMinPoseBytes;
  if (frames ? frames > most / objects : objects > most)
    throw InputError(path + ": " + (frames ? std::to_string(frames) + " frames of " : std::string("a frame of ")) +
                     std::to_string(objects) + " objects need at least " + std::to_string(kMinPoseBytes) +
                     " bytes a pose (16 numbers); the file's " + std::to_string(size) + " bytes hold at most " +
                     std::to_string(most) + " poses");
}

std::vector<Mesh> read_meshes(const std::string& path) {
  Tokens tokens(path);
  std::vector<Mesh> blocks;
  // Counts far beyond any mesh are typos or binary data, and would exhaust memory before failing.
  constexpr long long kMaxTriangles = 1LL << 31;
  while (!tokens.at_end()) {
    const long long count = tokens.integer("a triangle count");
    if (count <= 0 || count > kMaxTriangles)
      tokens.fail("mesh block " + std::to_string(blocks.size()) + " has triangle count " + std::to_string(count) +
                  "; it must be positive");
    // A triangle is 9 numbers, each at least a digit and a separator: a count the rest of the file
    // cannot hold fails here, not after allocating for it.
    const std::size_t most = (tokens.remaining() + 1) / (9 * kMinNumberBytes);
    if (std::size_t(count) > most)
      tokens.fail("mesh block " + std::to_string(blocks.size()) + " declares " + std::to_string(count) +
                  " triangles; the " + std::to_string(tokens.remaining()) + " bytes after it hold at most " +
                  std::to_string(most) + " (9 numbers a triangle)");
    Mesh& mesh = blocks.emplace_back();
    mesh.resize(std::size_t(count));
    for (auto& t : mesh)
      for (auto& v : t.v)
        for (int k = 0; k < 3; ++k) v[k] = tokens.number("a vertex coordinate");
  }
  if (blocks.empty()) throw InputError(path + ": no mesh block (expected a triangle count and its vertices)");
  return blocks;
}

}  // namespace

std::vector<Mesh> read_vcollide_meshes(const std::string& path) {
  return detail::out_of_memory_as_error(path, "reading its mesh blocks", [&] { return read_meshes(path); });
}

namespace {

std::string frames_of(std::size_t frames, std::size_t objects) {
  return std::to_string(frames) + (frames == 1 ? " frame of " : " frames of ") + std::to_string(objects) +
         (objects == 1 ? " object" : " objects");
}

// The frame-to-frame step of a reading of the poses as frames of `n` objects: the mean distance an
// object's origin moves from one frame to the next, over an even sample of the objects and frames.
double frame_step(const std::vector<Pose>& poses, std::size_t n) {
  constexpr std::size_t kSamples = 4096;
  const std::size_t steps = poses.size() - n, samples = std::min(steps, kSamples);
  double sum = 0;
  for (std::size_t s = 0; s < samples; ++s) {
    const std::size_t k = std::size_t((unsigned __int128)s * steps / samples);
    const Vec3<double> d = poses[k + n].affine.translation - poses[k].affine.translation;
    sum += std::sqrt(dot(d, d));
  }
  return sum / double(samples);
}

// A text transform file holds no object count: each candidate count (a divisor of the poses, two
// frames or more) is tried, and the one whose objects move least between frames is the layout.
// None where no count makes the motion continuous: still objects, or no motion to speak of.
struct Layout {
  std::size_t objects = 0;
  double step = 0, spread = 0;  ///< its frame step; the mean distance of an origin from their mean
};
std::optional<Layout> continuous_layout(const std::vector<Pose>& poses) {
  const std::size_t count = poses.size();
  constexpr std::size_t kSamples = 4096;
  Vec3<double> mean{0, 0, 0};
  const std::size_t samples = std::min(count, kSamples);
  for (std::size_t s = 0; s < samples; ++s) mean = mean + poses[s * count / samples].affine.translation;
  mean = (1.0 / double(samples)) * mean;
  double spread = 0;
  for (std::size_t s = 0; s < samples; ++s) {
    const Vec3<double> d = poses[s * count / samples].affine.translation - mean;
    spread += std::sqrt(dot(d, d));
  }
  spread /= double(samples);
  if (!(spread > 0)) return std::nullopt;
  std::vector<std::size_t> divisors;
  for (std::size_t d = 1; d * d <= count; ++d)
    if (count % d == 0) {
      divisors.push_back(d);
      if (d * d != count) divisors.push_back(count / d);
    }
  std::sort(divisors.begin(), divisors.end());
  std::optional<Layout> best;
  for (std::size_t n : divisors) {
    if (count / n < 2) break;
    const double step = frame_step(poses, n);
    // A multiple of the true count steps several frames at once: the smaller count wins a tie.
    if (!best || step < 0.95 * best->step) best = Layout{n, step, spread};
  }
  // Continuous: objects move a small part of the scene's extent a frame.
  if (!best || !(best->step < kContinuousStep * spread)) return std::nullopt;
  return best;
}

std::vector<Pose> read_poses(const std::string& path, std::size_t objects, std::size_t frames) {
  if (objects == 0) throw InputError(path + ": the object count must be positive");
  if (is_binary_pose_file(path)) {
    std::size_t declared = 0;
    std::vector<Pose> poses = read_binary_poses(path, declared);
    if (declared != objects)
      throw InputError(path + ": the file's header says " + std::to_string(declared) + " objects, not " +
                       std::to_string(objects));
    if (frames && poses.size() != frames * objects)
      throw InputError(path + ": the file's header says " + std::to_string(poses.size() / objects) + " frames, not " +
                       std::to_string(frames));
    return poses;
  }
  check_pose_file_size(path, objects, frames);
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
  if (frames) {
    if (poses.size() != frames * objects)
      throw InputError(path + ": " + std::to_string(poses.size()) + " poses is " +
                       std::to_string(poses.size() / objects) + " frames of " + std::to_string(objects) +
                       " objects, not " + std::to_string(frames));
    return poses;  // the layout as stated, whatever the motion says
  }
  // An object count that divides the poses but is not the file's: objects would jump between
  // frames, read as other objects' poses, and the pairs would be wrong without a word.
  if (const auto layout = continuous_layout(poses); layout && layout->objects != objects) {
    const std::size_t stated_frames = poses.size() / objects;
    const bool worse = stated_frames < 2 ? layout->step < kContinuousAgainstOneFrame * layout->spread
                                         : frame_step(poses, objects) > kWorseStep * layout->step;
    if (worse)
      throw InputError(path + ": " + std::to_string(poses.size()) + " poses move continuously as " +
                       frames_of(poses.size() / layout->objects, layout->objects) + ", not as " +
                       frames_of(stated_frames, objects) + "; to read them so, state the frame count too (--frames " +
                       std::to_string(stated_frames) + ")");
  }
  return poses;
}

}  // namespace

std::vector<Pose> read_vcollide_poses(const std::string& path, std::size_t objects, std::size_t frames) {
  return detail::out_of_memory_as_error(path, "reading its poses", [&] { return read_poses(path, objects, frames); });
}

std::size_t recorded_object_count(const std::string& trans_path, std::size_t objects) {
  if (objects) return objects;
  if (!is_binary_pose_file(trans_path))
    throw InputError(trans_path + ": --objects is required with a text transform file (it holds no object count)");
  read_binary_poses_header(trans_path, objects);
  return objects;
}

Replay load_vcollide(const std::string& mesh_path, const std::string& trans_path, std::size_t objects,
                     std::size_t frames) {
  // Object ids are 32-bit throughout (pairs, device arrays).
  if (objects >= (std::size_t(1) << 32))
    throw InputError(trans_path + ": " + std::to_string(objects) + " objects is more than the 2^32 - 1 supported");
  if (objects == 0) throw InputError(trans_path + ": the object count must be positive");
  // The counts against the transform file before anything is allocated for them.
  if (is_binary_pose_file(trans_path)) {
    std::size_t declared = 0;
    const std::size_t declared_frames = read_binary_poses_header(trans_path, declared);
    if (declared != objects)
      throw InputError(trans_path + ": the file's header says " + std::to_string(declared) + " objects, not " +
                       std::to_string(objects));
    if (frames && declared_frames != frames)
      throw InputError(trans_path + ": the file's header says " + std::to_string(declared_frames) + " frames, not " +
                       std::to_string(frames));
  } else {
    check_pose_file_size(trans_path, objects, frames);
  }
  Replay replay;
  replay.geometry.meshes = read_vcollide_meshes(mesh_path);
  const std::size_t blocks = replay.geometry.meshes.size();
  if (blocks != 1 && blocks != objects)
    throw InputError(mesh_path + ": " + std::to_string(blocks) + " mesh blocks for " + std::to_string(objects) +
                     " objects; expected 1 (instanced by every object) or " + std::to_string(objects));
  replay.poses = read_vcollide_poses(trans_path, objects, frames);
  detail::out_of_memory_as_error(trans_path, "for the objects' meshes", [&] {
    replay.geometry.object_mesh.resize(objects);
    for (std::size_t i = 0; i < objects; ++i) replay.geometry.object_mesh[i] = blocks == 1 ? 0 : uint32_t(i);
  });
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

std::vector<Pose> read_binary(const std::string& path, std::size_t& objects) {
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

}  // namespace

std::vector<Pose> read_binary_poses(const std::string& path, std::size_t& objects) {
  return detail::out_of_memory_as_error(path, "reading its poses", [&] { return read_binary(path, objects); });
}

std::size_t read_binary_poses_header(const std::string& path, std::size_t& objects) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  const BinaryPoseHeader h = read_header(in, path);
  objects = std::size_t(h.objects);
  return std::size_t(h.frames);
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
