// libFuzzer target: the binary pose file (CLDPOSE1): its header alone, as `collide run` reads it for
// the object count, then the whole file.
#include "collide/io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  collide::fuzz::read_input(data, size, ".poses", [](const std::string& path) {
    std::size_t objects = 0;
    collide::read_binary_poses_header(path, objects);
    collide::read_binary_poses(path, objects);
  });
  return 0;
}
