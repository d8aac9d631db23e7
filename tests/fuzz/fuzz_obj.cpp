// libFuzzer target: the OBJ reader (read_obj, through tinyobjloader).
#include "collide/io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  collide::fuzz::read_input(data, size, ".obj", [](const std::string& path) { collide::read_obj(path); });
  return 0;
}
