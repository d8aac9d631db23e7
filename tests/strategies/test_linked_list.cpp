// linked-list keeps only its candidates between frames: on a lattice, where every object overlaps a
// whole slab of others on each axis and only its neighbours on all three, its memory stays linear in
// the objects and candidates, and its pairs are brute force's frame after frame.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <string>

#include "collide/random.hpp"
#include "generators/meshes.hpp"
#include "strategies/registry.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

std::size_t resident_bytes() {
  std::size_t pages = 0, resident = 0;
  std::ifstream("/proc/self/statm") >> pages >> resident;
  return resident * std::size_t(sysconf(_SC_PAGESIZE));
}

// The process's peak resident memory since the last reset_peak_resident() (VmHWM).
std::size_t peak_resident_bytes() {
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) return std::size_t(std::stoull(line.substr(6))) * 1024;  // in kB
  return 0;
}

// Starts the peak afresh from what is resident now, so that what earlier tests in this process
// allocated (a GPU context, a large scene) does not count. False where the kernel does not allow it.
bool reset_peak_resident() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return bool(clear) && peak_resident_bytes() > 0;
}

std::vector<Pair> sorted_pairs(BroadPhase& broad, std::span<const Pose> poses) {
  std::vector<Pair> pairs;
  broad.find_pairs(poses, pairs);
  std::sort(pairs.begin(), pairs.end());
  return pairs;
}

TEST(LinkedList, MemoryStaysLinearOnALattice) {
  const uint64_t seed = test::test_seed();
  COLLIDE_SEED_TRACE(seed);
  // 20^3 unit cubes one apart: their boxes (V-Collide's cubes about the bounding sphere, 1.73 a side)
  // reach the 26 neighbours, and on each axis the 1,200 objects of three slabs.
  constexpr int kSide = 20;
  SceneGeometry geometry;
  geometry.meshes = {make_cube(0.5)};
  geometry.object_mesh.assign(kSide * kSide * kSide, 0);
  const std::size_t n = geometry.object_count();
  std::vector<std::vector<Pose>> frames(3);
  for (std::size_t f = 0; f < frames.size(); ++f)
    for (std::size_t i = 0; i < n; ++i) {
      // Later frames jiggle every object by up to 0.2: overlaps start and end on every axis.
      auto jiggle = [&](uint64_t k) { return f ? 0.4 * (uniform(seed, f, 3 * i + k) - 0.5) : 0.0; };
      const Vec3<double> at{double(i % kSide) + jiggle(0), double(i / kSide % kSide) + jiggle(1),
                            double(i / (kSide * kSide)) + jiggle(2)};
      frames[f].push_back(make_similarity_pose(Mat3<double>::identity(), 1.0, at));
    }

  std::unique_ptr<BroadPhase> linked = find_broad("linked-list").make(StrategyOptions{});
  std::unique_ptr<BroadPhase> brute = find_broad("brute-force").make(StrategyOptions{});
  linked->prepare(geometry);
  brute->prepare(geometry);
  std::vector<std::vector<Pair>> found;
  if (!reset_peak_resident()) GTEST_SKIP() << "the peak resident memory cannot be reset here (/proc/self/clear_refs)";
  const std::size_t before = resident_bytes();
  for (const auto& poses : frames) found.push_back(sorted_pairs(*linked, poses));
  const std::size_t grown = peak_resident_bytes() - std::min(peak_resident_bytes(), before);
  // The lists and about 13 candidates an object take a few megabytes; a count for every pair that
  // overlaps on some axis took hundreds.
  EXPECT_LT(grown, std::size_t(64) << 20)
      << "linked-list's peak memory grew " << (grown >> 20) << " MB on " << n << " objects";
  for (std::size_t f = 0; f < frames.size(); ++f) {
    SCOPED_TRACE("frame " + std::to_string(f));
    const std::vector<Pair> expected = sorted_pairs(*brute, frames[f]);
    EXPECT_GT(expected.size(), 10 * n);  // the lattice's neighbours touch
    EXPECT_EQ(found[f], expected);
  }
}

}  // namespace
}  // namespace collide
