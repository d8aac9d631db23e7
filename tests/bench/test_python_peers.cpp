// The Python peers (bench/python_peers.hpp): the harness refuses any answer file that departs from
// the format with one line, and the Warp and Newton peers, on Warp's CPU device (or the GPU where
// that is what their Warp has), give the oracle's pairs. Where they cannot run here, those tests
// report skipped with the probes' reasons.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "bench/bench.hpp"
#include "bench/python_peers.hpp"
#include "collide/error.hpp"
#include "collide/io.hpp"
#include "generators/scenes.hpp"
#include "test_support.hpp"

namespace collide::bench {
namespace {

const std::string kGood =
    "collide-peer 1\n"
    "peer warp 1.19.0 cuda:0 float\n"
    "frames 2\n"
    "frame 0 2\n"
    "0 3\n"
    "1 2\n"
    "frame 1 0\n"
    "timed 2\n"
    "time 2.5e-04\n"
    "time 3.0e-04\n"
    "end\n";

PeerAnswer parse(const std::string& text, std::size_t objects = 4) {
  std::istringstream in(text);
  return parse_peer_answer(in, "answer", objects);
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  if (at == std::string::npos) throw std::logic_error("no '" + from + "' in the answer");
  return text.replace(at, from.size(), to);
}

TEST(PythonPeers, AWellFormedAnswerParses) {
  const PeerAnswer a = parse(kGood);
  EXPECT_EQ(a.name, "warp");
  EXPECT_EQ(a.version, "1.19.0");
  EXPECT_EQ(a.device, "cuda:0");
  EXPECT_EQ(a.precision, "float");
  ASSERT_EQ(a.frames.size(), 2u);
  EXPECT_EQ(a.frames[0], (std::vector<Pair>{{0, 3}, {1, 2}}));
  EXPECT_TRUE(a.frames[1].empty());
  EXPECT_EQ(a.seconds, (std::vector<double>{2.5e-4, 3.0e-4}));
}

// Each departure is one line naming the answer and the line it found wrong.
TEST(PythonPeers, AMalformedAnswerIsOneClearLine) {
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"", "line 1"},
      {replaced(kGood, "collide-peer 1", "collide-peer 2"), "line 1"},
      {replaced(kGood, "peer warp 1.19.0 cuda:0 float", "peer warp 1.19.0"), "line 2"},
      {replaced(kGood, "frames 2", "frames two"), "line 3"},
      {replaced(kGood, "frame 0 2", "frame 1 2"), "line 4"},
      {replaced(kGood, "frame 0 2", "frame 0 3"), "line 7"},  // a pair too few: the next frame's record
      {replaced(kGood, "0 3\n1 2", "1 2\n0 3"), "line 6"},    // unsorted
      {replaced(kGood, "0 3\n1 2", "0 3\n0 3"), "line 6"},    // twice
      {replaced(kGood, "0 3", "3 0"), "line 5"},              // not i < j
      {replaced(kGood, "0 3", "0 4"), "line 5"},              // no such object
      {replaced(kGood, "0 3", "0 -3"), "line 5"},             // no count
      {replaced(kGood, "0 3", "0 3 1"), "line 5"},            // three ids
      {replaced(kGood, "time 3.0e-04", "time -3.0e-04"), "line 10"},
      {replaced(kGood, "time 3.0e-04", "time nan"), "line 10"},
      {replaced(kGood, "time 3.0e-04", "time 3.0e-04s"), "line 10"},
      {replaced(kGood, "timed 2", "timed 3"), "line 11"},  // a time too few: 'end' comes instead
      {replaced(kGood, "end\n", ""), "line 11"},           // cut short
      {kGood + "frame 2 0\n", "line 12"},                  // something after 'end'
  };
  for (const auto& [text, where] : bad) {
    try {
      parse(text);
      ADD_FAILURE() << "accepted:\n" << text;
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      EXPECT_EQ(message.rfind("answer: " + where + ":", 0), 0u) << message;
    }
  }
}

// A peer program of the peers folder's name: the probe succeeds, the answer is whatever `answer`
// holds (written where the harness asks for it).
class FakePeer {
 public:
  explicit FakePeer(const std::string& answer) {
    dir_ = std::filesystem::temp_directory_path() / ("collide-fake-peer-" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    std::ofstream(dir_ / "answer") << answer;
    std::ofstream(dir_ / "warp_peer.py") << "import shutil, sys\n"
                                            "out = sys.argv[sys.argv.index('--out') + 1]\n"
                                            "if '--probe' in sys.argv:\n"
                                            "    open(out, 'w').write('peer warp 0.0 cpu\\n')\n"
                                            "else:\n"
                                            "    shutil.copy('"
                                         << (dir_ / "answer").string() << "', out)\n";
  }
  ~FakePeer() { std::filesystem::remove_all(dir_); }
  PeerEnvironment environment() const { return {"python3", "cpu", dir_.string()}; }

 private:
  std::filesystem::path dir_;
};

Replay small_replay(std::size_t frames) {
  BrownianOptions o;
  o.objects = 4;
  o.triangles = 8;
  o.frames = frames;
  return record_motion(make_brownian(o));
}

TEST(PythonPeers, APeerWhoseAnswerIsMalformedFailsTheCaseInOneLine) {
  const FakePeer fake(replaced(kGood, "0 3", "3 0"));
  const PeerEnvironment env = fake.environment();
  ASSERT_TRUE(probe_python_peer(find_python_peer("warp"), env).runs);
  try {
    run_python_peer(find_python_peer("warp"), env, small_replay(2), Precision::Float, 2);
    FAIL() << "a malformed answer was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 5"), std::string::npos) << e.what();
  }
}

// A well-formed answer for another scene (its frames, its precision, its timed frames) is refused too.
TEST(PythonPeers, AnAnswerForAnotherRunIsRefused) {
  const FakePeer fake(kGood);
  const PeerEnvironment env = fake.environment();
  const PythonPeer& warp = find_python_peer("warp");
  EXPECT_NO_THROW(run_python_peer(warp, env, small_replay(2), Precision::Float, 2));
  EXPECT_THROW(run_python_peer(warp, env, small_replay(3), Precision::Float, 2), InputError);
  EXPECT_THROW(run_python_peer(warp, env, small_replay(2), Precision::Double, 2), InputError);
  EXPECT_THROW(run_python_peer(warp, env, small_replay(2), Precision::Float, 3), InputError);
  EXPECT_THROW(run_python_peer(warp, env, small_replay(2), Precision::Exact, 2), UnsupportedError);
}

// The peers suite holds a row for each peer, precision and scene where the peer's program runs, with
// its version and device in `params`; a peer that cannot run, or whose scene is beyond its reach,
// is skipped with the reason.
TEST(PythonPeers, ThePeersSuiteRunsThemWhereTheyRunAndSaysWhyNotElsewhere) {
  const FakePeer fake(kGood);  // a warp_peer.py that probes as Warp on the CPU; no newton_peer.py
  const PeerEnvironment env = fake.environment();
  ::setenv("COLLIDE_PEER_DIR", env.dir.c_str(), 1);
  ::setenv("COLLIDE_PEER_DEVICE", "cpu", 1);
  const Suite suite = make_suite("peers");
  ::unsetenv("COLLIDE_PEER_DIR");
  ::unsetenv("COLLIDE_PEER_DEVICE");
  std::set<std::pair<std::size_t, std::string>> warp_rows;
  for (const BenchCase& c : suite.cases) {
    if (c.python_peer.empty()) continue;
    EXPECT_EQ(c.python_peer, "warp") << c.name(suite.name);
    const nlohmann::json params = c.params(suite.name);
    EXPECT_EQ(params["peer_version"], "0.0");
    EXPECT_EQ(params["peer_device"], "cpu");
    EXPECT_GT(c.iterations, 0);
    warp_rows.insert({c.objects(), params["precision"].get<std::string>()});
  }
  EXPECT_TRUE(warp_rows.count({262144, "float"}) && warp_rows.count({262144, "double"}));
  EXPECT_TRUE(warp_rows.count({1024, "float"}) && warp_rows.count({1024, "double"}));
  const auto skipped = [&](const std::string& fragment) {
    return std::any_of(suite.skipped.begin(), suite.skipped.end(),
                       [&](const std::string& s) { return s.find(fragment) != std::string::npos; });
  };
  EXPECT_TRUE(skipped("N:1024/T:8/broad:newton-sap/narrow:newton-sap/precision:float: python3 newton_peer.py: "));
  EXPECT_TRUE(skipped("N:262144/T:24/broad:newton-sap/narrow:newton-sap/precision:float: Newton's model"));
  EXPECT_TRUE(skipped("N:65536/T:24/broad:newton-nxn/narrow:newton-nxn/precision:float: Newton's all-pairs"));
}

TEST(PythonPeers, AProgramThatFailsSaysWhy) {
  PeerEnvironment env = peer_environment();
  env.python = "/nonexistent/python3";
  const PeerProbe probe = probe_python_peer(find_python_peer("warp"), env);
  EXPECT_FALSE(probe.runs);
  EXPECT_NE(probe.reason.find("/nonexistent/python3"), std::string::npos) << probe.reason;
}

// Where a peer runs here: on Warp's CPU device (the build machine, where scripts/test installs the
// wheels), else on the GPU (a GPU host's packed Warp has no CPU backend); the reasons where neither.
std::optional<PeerEnvironment> where_runs(const std::string& peer, std::string& why_not) {
  for (const char* device : {"cpu", "cuda"}) {
    PeerEnvironment env = peer_environment();
    env.device = device;
    const PeerProbe probe = probe_python_peer(find_python_peer(peer), env);
    if (probe.runs) return env;
    why_not += std::string(why_not.empty() ? "" : "; ") + device + ": " + probe.reason;
  }
  return std::nullopt;
}

#define PEER_OR_SKIP(env, peer)                                                        \
  std::string why_not_##env;                                                           \
  const std::optional<PeerEnvironment> found_##env = where_runs(peer, why_not_##env);  \
  if (!found_##env) GTEST_SKIP() << (peer) << " does not run here: " << why_not_##env; \
  const PeerEnvironment env = *found_##env;                                            \
  SCOPED_TRACE(std::string(peer) + " on " + env.device)

RunResult oracle_of(const Replay& replay) {
  PipelineConfig oracle = test::reference_config(Precision::Exact);
  if (replay.geometry.object_count() > 64) {  // the harness's oracle for larger scenes (bench/harness.cpp)
    oracle.broad = "cell-sweep";
    oracle.narrow = "obb-tree";
    oracle.options.precision = Precision::Filtered;
  }
  return run_replay(replay, oracle);
}

void expect_oracle_pairs(const Replay& replay, std::size_t least_contacts) {
  PEER_OR_SKIP(env, "warp");
  const RunResult truth = oracle_of(replay);
  const std::size_t contacts = test::total_pairs(truth);
  ASSERT_GE(contacts, least_contacts) << "the scene must have contacts for the comparison to mean anything";
  for (Precision precision : {Precision::Float, Precision::Double}) {
    const PeerAnswer answer = run_python_peer(find_python_peer("warp"), env, replay, precision, 2);
    EXPECT_EQ(answer.device.substr(0, 3), env.device.substr(0, 3));
    const Disagreement d = disagreement(truth.frames, answer.frames);
    EXPECT_EQ(d.missed, 0u) << to_string(precision) << ": pairs of the oracle's the peer missed";
    EXPECT_EQ(d.extra, 0u) << to_string(precision) << ": pairs the peer gave that the oracle does not";
    EXPECT_TRUE(answer.frames == truth.frames) << to_string(precision);
  }
}

TEST(PythonPeers, WarpGivesTheOraclesPairsOnTheVCollideSample) {
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  expect_oracle_pairs(load_vcollide(dir + "/obj20.inp", dir + "/trans", 20), 10);
}

TEST(PythonPeers, WarpGivesTheOraclesPairsOnABrownianScene) {
  BrownianOptions o;
  o.objects = 300;
  o.triangles = 24;
  o.frames = 6;
  expect_oracle_pairs(record_motion(make_brownian(o)), 50);
}

// Several meshes, scales and orientations: the peer's meshes come from one block an object.
TEST(PythonPeers, WarpGivesTheOraclesPairsOnAMixedScene) {
  expect_oracle_pairs(test::record(test::random_scene(20261214, 120, 4, 2.0)), 10);
}

// Newton decides a mesh pair by its own contacts: exactly the oracle's pairs on the V-Collide
// sample, and on a Brownian scene almost all of them and nothing the oracle sees apart.
TEST(PythonPeers, NewtonGivesTheOraclesPairsOnTheVCollideSample) {
  const std::string dir = test::vcollide_sample_dir();
  REQUIRE_VCOLLIDE_SAMPLE(dir);
  const Replay replay = load_vcollide(dir + "/obj20.inp", dir + "/trans", 20);
  const RunResult truth = oracle_of(replay);
  for (const char* name : {"newton-sap", "newton-nxn"}) {
    PEER_OR_SKIP(env, name);
    const PeerAnswer answer = run_python_peer(find_python_peer(name), env, replay, Precision::Float, 2);
    const Disagreement d = disagreement(truth.frames, answer.frames);
    EXPECT_EQ(d.missed, 0u) << name;
    EXPECT_EQ(d.extra, 0u) << name;
  }
}

TEST(PythonPeers, NewtonFindsAlmostEveryOraclePairOnABrownianScene) {
  PEER_OR_SKIP(env, "newton-sap");
  BrownianOptions o;
  o.objects = 300;
  o.triangles = 24;
  o.frames = 6;
  const Replay replay = record_motion(make_brownian(o));
  const RunResult truth = oracle_of(replay);
  const std::size_t contacts = test::total_pairs(truth);
  ASSERT_GE(contacts, 50u);
  const PeerAnswer answer = run_python_peer(find_python_peer("newton-sap"), env, replay, Precision::Float, 2);
  const Disagreement d = disagreement(truth.frames, answer.frames);
  EXPECT_LE(double(d.missed), 0.02 * double(contacts)) << d.missed << " of " << contacts << " missed";
  EXPECT_EQ(d.extra, 0u);
}

}  // namespace
}  // namespace collide::bench
