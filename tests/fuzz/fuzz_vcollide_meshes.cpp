// libFuzzer target: the V-Collide mesh reader (read_vcollide_meshes).
#include "collide/io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  collide::fuzz::read_input(data, size, ".inp", [](const std::string& path) { collide::read_vcollide_meshes(path); });
  return 0;
}
