// libFuzzer target: what follows an accepted mesh file. Each block becomes two objects, the second
// shifted by less than the mesh's size, over two frames, through the default phases (linked-list,
// obb-tree) and through cell-sweep and all-triangles: a mesh the reader accepts must not crash the
// boxes, the trees or the triangle tests.
#include <algorithm>

#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "fuzz_support.hpp"
#include "pipeline/pipeline.hpp"

namespace {

void detect(const collide::SceneGeometry& geometry, const std::vector<collide::Pose>& frames, const char* broad,
            const char* narrow) {
  collide::PipelineConfig config;
  config.broad = broad;
  config.narrow = narrow;
  collide::Pipeline pipeline(geometry, config);
  const std::size_t n = geometry.object_count();
  for (std::size_t f = 0; f * n < frames.size(); ++f) pipeline.detect({frames.data() + f * n, n});
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  collide::fuzz::read_input(data, size, ".inp", [](const std::string& path) {
    collide::SceneGeometry geometry;
    geometry.meshes = collide::read_vcollide_meshes(path);
    std::size_t triangles = 0;
    for (const collide::Mesh& mesh : geometry.meshes) triangles += mesh.size();
    if (triangles > 4096) return;  // all-triangles is quadratic: the time would go there, not to finding
    std::vector<collide::Pose> frames;
    for (int f = 0; f < 2; ++f)
      for (uint32_t m = 0; m < geometry.meshes.size(); ++m)
        for (int k = 0; k < 2; ++k) {
          if (f == 0) geometry.object_mesh.push_back(m);
          const double shift = k * (0.25 + 0.5 * f);
          frames.push_back(
              collide::make_similarity_pose(collide::Mat3<double>::identity(), 1.0, {shift, shift / 2, 0}));
        }
    detect(geometry, frames, "linked-list", "obb-tree");
    detect(geometry, frames, "cell-sweep", "all-triangles");
  });
  return 0;
}
