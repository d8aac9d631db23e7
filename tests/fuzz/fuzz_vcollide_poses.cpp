// libFuzzer target: the V-Collide transform reader (read_vcollide_poses). The first byte is the
// object count (1 to 32, as a caller's --objects), the rest the file; a rest that starts with the
// binary magic goes through the binary reader, as `collide run --trans` takes it.
#include "collide/io.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t objects = data[0] % 32 + 1;
  collide::fuzz::read_input(data + 1, size - 1, ".trans",
                            [&](const std::string& path) { collide::read_vcollide_poses(path, objects); });
  return 0;
}
