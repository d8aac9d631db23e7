#pragma once
// Scene files: V-Collide's nbody text format and OBJ meshes. Readers throw InputError with one line
// naming the file, the line and what was wrong.
#include <string>
#include <vector>

#include "collide/scene.hpp"

namespace collide {

/// A V-Collide mesh file: one or more blocks, each a triangle count T then 9*T numbers.
std::vector<Mesh> read_vcollide_meshes(const std::string& path);

/// A V-Collide transform file for `objects` objects: 16 numbers per object per frame, row-major
/// 4x4 applied to column vectors. Every matrix must be an invertible affine map.
std::vector<Pose> read_vcollide_poses(const std::string& path, std::size_t objects);

/// Both files: one mesh block is instanced for every object, otherwise one block per object.
Replay load_vcollide(const std::string& mesh_path, const std::string& trans_path, std::size_t objects);

/// Writes meshes as V-Collide blocks (one block when every object shares one mesh).
void write_vcollide_meshes(const std::string& path, const std::vector<Mesh>& blocks);
/// Writes poses frame after frame, with enough digits to read back the same doubles.
void write_vcollide_poses(const std::string& path, const std::vector<Pose>& poses);
/// The blocks a scene's geometry needs in the V-Collide format.
std::vector<Mesh> vcollide_blocks(const SceneGeometry& geometry);

/// An OBJ mesh through tinyobjloader, polygons triangulated.
Mesh read_obj(const std::string& path);
void write_obj(const std::string& path, const Mesh& mesh);

}  // namespace collide
