// The peers (FCL, Bullet) read the same scenes as every strategy; these tests hold them to the
// exact oracle where they agree with it and record where they do not. A peer that was not built
// (its Debian package absent) reports skipped.
#include <gtest/gtest.h>

#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/pose.hpp"
#include "test_support.hpp"

namespace collide {
namespace {

using test::config;

bool has_narrow(const std::string& name) {
  for (const auto& s : narrow_strategies())
    if (s.name == name) return true;
  return false;
}

#define SKIP_WITHOUT(peer) \
  if (!has_narrow(peer)) GTEST_SKIP() << "peer " << peer << " not built (its Debian package was absent)"

// A fixed scene: the peers decide near-touching pairs with tolerances of their own, so what these
// tests claim of them is claimed of one scene (mixed meshes, scales and orientations), not of a
// fresh random one each run.
const Replay& random_replay() {
  static const Replay r = test::record(test::random_scene(20261214, 120, 6, 2.0));
  return r;
}

// A peer's broad phase over its own boxes must keep every pair that touches.
TEST(Peers, BroadPhasesKeepEveryContact) {
  const RunResult truth = run_replay(random_replay(), test::reference_config(Precision::Exact));
  const std::size_t contacts = test::total_pairs(truth);
  ASSERT_GT(contacts, 10u);
  std::size_t peers = 0;
  for (const char* peer : {"fcl", "bullet"}) {
    if (!has_narrow(peer)) continue;
    ++peers;
    const RunResult got = run_replay(random_replay(), config(peer, "all-triangles", Precision::Exact));
    EXPECT_EQ(got.frames, truth.frames) << peer;
  }
  if (!peers) GTEST_SKIP() << "no peer built";
}

// FCL's triangle tests on scenes with no contact within rounding: exactly the oracle's pairs.
TEST(Peers, FclEqualsTheOracleOnAMixedScene) {
  SKIP_WITHOUT("fcl");
  const RunResult truth = run_replay(random_replay(), test::reference_config(Precision::Exact));
  for (const char* narrow : {"fcl", "fcl-obb"}) {
    EXPECT_EQ(run_replay(random_replay(), config("fcl", narrow)).frames, truth.frames) << narrow;
    EXPECT_EQ(run_replay(random_replay(), config(kReferenceBroad, narrow)).frames, truth.frames) << narrow;
  }
}

// Bullet misses no contact of this scene; GJK on GImpact's triangles also reports some pairs that
// are apart (the peers suite counts them as false positives).
TEST(Peers, BulletMissesNoContactOnAMixedScene) {
  SKIP_WITHOUT("bullet");
  const RunResult truth = run_replay(random_replay(), test::reference_config(Precision::Exact));
  const Disagreement d = disagreement(truth.frames, run_replay(random_replay(), config("bullet", "bullet")).frames);
  EXPECT_EQ(d.missed, 0u);
  const std::size_t contacts = test::total_pairs(truth);
  std::printf("bullet on %zu contacts: %zu missed, %zu extra\n", contacts, d.missed, d.extra);
}

TEST(Peers, VCollideSampleEqualsTheReference) {
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  const Replay replay = load_vcollide(dir + "/obj20.inp", dir + "/trans", 20);
  const RunResult reference = run_replay(replay, test::reference_config(Precision::Exact));
  std::size_t peers = 0;
  for (const char* peer : {"fcl", "bullet"}) {
    if (!has_narrow(peer)) continue;
    ++peers;
    EXPECT_EQ(run_replay(replay, config(peer, peer)).frames, reference.frames) << peer;
  }
  if (!peers) GTEST_SKIP() << "no peer built";
}

// Peers move objects rigidly: other modes, changing scales and shears are refused with the object.
TEST(Peers, RefuseWhatTheyCannotModel) {
  SKIP_WITHOUT("fcl");
  Replay r = random_replay();
  EXPECT_THROW(run_replay(r, config("fcl", "fcl", Precision::Float)), UnsupportedError);
  const std::size_t n = r.geometry.object_count();
  Pose& later = r.poses[n + 3];  // object 3 in frame 1
  later = make_similarity_pose((1.0 / later.scale) * later.affine.linear, 2 * later.scale, later.affine.translation);
  for (const char* peer : {"fcl", "bullet"}) {
    if (!has_narrow(peer)) continue;
    try {
      run_replay(r, config(peer, peer));
      ADD_FAILURE() << peer << " accepted a changing scale";
    } catch (const UnsupportedError& e) {
      EXPECT_NE(std::string(e.what()).find("object 3 changes its scale"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace collide
