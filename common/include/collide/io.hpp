#pragma once
// Scene files: V-Collide's nbody text format and OBJ meshes. Readers throw InputError with one line
// naming the file, the line and what was wrong, quoting at most a few dozen characters of it; a
// declared count is checked against the file's size before anything is allocated for it, and
// binary data stops the read at its first bytes. Where memory runs out all the same, they throw
// ResourceError naming the file and what was being read.
#include <fstream>
#include <span>
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

/// A V-Collide mesh file: one or more blocks, each a triangle count T then 9*T numbers.
std::vector<Mesh> read_vcollide_meshes(const std::string& path);

/// A V-Collide transform file for `objects` objects: 16 numbers per object per frame, row-major
/// 4x4 applied to column vectors. Every matrix must be an invertible affine map. A text file holds
/// no object count: without `frames`, one that divides the poses but makes every object jump
/// between frames, where another count makes them move continuously, is refused, the error saying
/// which count the motion shows; with `frames` (not 0), the file must hold exactly that many frames
/// and the count is taken as given. A binary pose file (below) is read as such, its header checked
/// against `objects` (and `frames`).
std::vector<Pose> read_vcollide_poses(const std::string& path, std::size_t objects, std::size_t frames = 0);

/// The binary pose file, for replays too large for text: a 32-byte header (the 8 bytes
/// "CLDPOSE1", then little-endian uint64 objects, uint64 frames, uint32 12 (doubles a pose),
/// uint32 0), then frame after frame each object's pose as the first three rows of its 4x4 matrix,
/// 12 little-endian float64 (the fourth row is 0 0 0 1). Files named *.poses are written so.
inline constexpr char kBinaryPoseMagic[8] = {'C', 'L', 'D', 'P', 'O', 'S', 'E', '1'};
bool is_binary_pose_file(const std::string& path);
bool names_binary_pose_file(const std::string& path);  ///< ends in .poses
/// The poses of a binary pose file, and its object count in `objects`.
std::vector<Pose> read_binary_poses(const std::string& path, std::size_t& objects);
/// Its header alone, checked against the file's size: the frames, and the object count in `objects`.
std::size_t read_binary_poses_header(const std::string& path, std::size_t& objects);

/// A recorded run's object count: `objects` where given (not 0), else the binary pose file's header's;
/// InputError for a text transform file, which holds none (the command line's --objects gives it).
std::size_t recorded_object_count(const std::string& trans_path, std::size_t objects);

/// Both files: one mesh block is instanced for every object, otherwise one block per object. The
/// counts are checked against the transform file's size (its header) before either file is read.
Replay load_vcollide(const std::string& mesh_path, const std::string& trans_path, std::size_t objects,
                     std::size_t frames = 0);

/// Writes meshes as V-Collide blocks (one block when every object shares one mesh).
void write_vcollide_meshes(const std::string& path, const std::vector<Mesh>& blocks);
/// Writes the blocks vcollide_blocks(geometry) holds, without copying a mesh for each object.
void write_vcollide_meshes(const std::string& path, const SceneGeometry& geometry);
/// Writes poses frame after frame, with enough digits to read back the same doubles (a *.poses
/// path: the binary pose file, the same doubles).
void write_vcollide_poses(const std::string& path, const std::vector<Pose>& poses, std::size_t objects);
/// Writes a transform file a frame at a time, as write_vcollide_poses writes them all at once:
/// a long run's poses need not fit in memory. A *.poses path gets the binary pose file.
class PoseFileWriter {
 public:
  PoseFileWriter(const std::string& path, std::size_t objects);
  void write(std::span<const Pose> poses);
  /// Throws InputError naming the file where a write failed.
  void close();

 private:
  std::string path_;
  std::ofstream out_;
  bool binary_;
  std::size_t objects_, poses_ = 0;
};
/// The blocks a scene's geometry needs in the V-Collide format.
std::vector<Mesh> vcollide_blocks(const SceneGeometry& geometry);

/// An OBJ mesh through tinyobjloader, polygons triangulated.
Mesh read_obj(const std::string& path);
void write_obj(const std::string& path, const Mesh& mesh);

}  // namespace collide
