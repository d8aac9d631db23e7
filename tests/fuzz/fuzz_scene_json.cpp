// libFuzzer target: the JSON scene reader (read_scene_json). Mesh specs resolve to one fixed
// triangle: the target is the reader, not the generators (whose sizes a spec chooses) nor the files
// a spec may name.
#include "collide/scene_description.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const collide::MeshResolver one_triangle = [](const nlohmann::json&, const std::string&, const std::string&) {
    collide::Mesh mesh(1);
    mesh[0].v[0] = {0, 0, 0};
    mesh[0].v[1] = {1, 0, 0};
    mesh[0].v[2] = {0, 1, 0};
    return mesh;
  };
  collide::fuzz::read_input(data, size, ".json", [&](const std::string& path) {
    const collide::SceneDescription scene = collide::read_scene_json(path, one_triangle);
    scene.geometry();  // what every caller does next with what the reader accepted
  });
  return 0;
}
