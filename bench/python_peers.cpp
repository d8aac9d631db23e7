#include "python_peers.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <istream>
#include <map>
#include <sstream>

#include "collide/error.hpp"
#include "collide/io.hpp"

namespace collide::bench {
namespace fs = std::filesystem;
namespace {

std::string env_or(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value && *value ? value : fallback;
}

std::string quoted(const std::string& word) {
  std::string out = "'";
  for (char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A scratch folder of its own, removed with everything in it when the run is done.
class ScratchDir {
 public:
  ScratchDir() {
    std::string pattern = (fs::temp_directory_path() / "collide-peer-XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw std::runtime_error("cannot make a temporary folder under " + pattern);
    path_ = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string last_line_of(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  return last.empty() ? "(it printed nothing)" : excerpt(last, 300);
}

// The program's exit status (-1: it did not run to an exit), its output in `log`.
int run_program(const PythonPeer& peer, const PeerEnvironment& env, const std::vector<std::string>& args,
                const std::string& log) {
  std::string command = quoted(env.python);
  command += ' ';
  command += quoted((fs::path(env.dir) / peer.program).string());
  for (const std::string& a : peer.args) {
    command += ' ';
    command += quoted(a);
  }
  for (const std::string& a : args) {
    command += ' ';
    command += quoted(a);
  }
  command += " >";
  command += quoted(log);
  command += " 2>&1 </dev/null";
  const int status = std::system(command.c_str());
  return status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::vector<std::string> words_of(const std::string& line) {
  std::istringstream in(line);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// The answer file, line by line, each failure one line naming the file and the line.
class AnswerReader {
 public:
  AnswerReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}

  std::vector<std::string> next(const std::string& expected) {
    std::string line;
    ++number_;
    if (!std::getline(in_, line)) {
      at_eof_ = true;
      fail("the file ends where '" + expected + "' was expected");
    }
    line_ = line;
    return words_of(line);
  }
  // A record "<keyword> <fields...>" with exactly `fields` fields.
  std::vector<std::string> record(const std::string& keyword, std::size_t fields, const std::string& expected) {
    std::vector<std::string> w = next(expected);
    if (w.size() != fields + 1 || w[0] != keyword) fail("expected '" + expected + "'");
    return w;
  }
  uint64_t count(const std::string& word, const std::string& what) {
    if (word.empty() || word.size() > 12 || word.find_first_not_of("0123456789") != std::string::npos)
      fail(what + " '" + excerpt(word) + "' is no count");
    return std::stoull(word);
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw InputError(source_ + ": line " + std::to_string(number_) + ": " + what +
                     (at_eof_ ? "" : ", got '" + excerpt(line_) + "'"));
  }
  // Only blank lines may follow.
  void expect_end() {
    for (std::string rest; std::getline(in_, rest);) {
      ++number_;
      line_ = rest;
      if (rest.find_first_not_of(" \t\r") != std::string::npos) fail("nothing may follow 'end'");
    }
  }

 private:
  std::istream& in_;
  std::string source_, line_;
  std::size_t number_ = 0;
  bool at_eof_ = false;
};

const char* const kNewtonBuild = "Newton's model is built in Python a body at a time: minutes a case above 64K objects";

}  // namespace

const std::vector<PythonPeer>& python_peers() {
  static const std::vector<PythonPeer> peers = {
      {"warp", "warp_peer.py", {}, {Precision::Float, Precision::Double}},
      {"newton-sap", "newton_peer.py", {"--broad-phase", "sap"}, {Precision::Float}, 65536, kNewtonBuild},
      // Newton's convex route: each object as its convex hull, GJK/MPR.
      {"newton-sap-hull",
       "newton_peer.py",
       {"--broad-phase", "sap", "--shape", "hull"},
       {Precision::Float},
       65536,
       kNewtonBuild},
      // All pairs of boxes, as the "where it fits": N^2 / 2 box tests a frame.
      {"newton-nxn",
       "newton_peer.py",
       {"--broad-phase", "nxn"},
       {Precision::Float},
       16384,
       "Newton's all-pairs broad phase tests N^2/2 boxes a frame: run up to 16K objects"}};
  return peers;
}

const PythonPeer& find_python_peer(const std::string& name) {
  for (const PythonPeer& p : python_peers())
    if (p.name == name) return p;
  throw UnsupportedError("no Python peer named '" + name + "'");
}

PeerEnvironment peer_environment() {
  std::string dir = env_or("COLLIDE_PEER_DIR", "");
  if (dir.empty()) {
    std::error_code error;
    const fs::path installed = fs::read_symlink("/proc/self/exe", error).parent_path() / "../share/collide-lab/peers";
    dir = !error && fs::is_directory(installed) ? fs::weakly_canonical(installed).string() : COLLIDE_SOURCE_PEER_DIR;
  }
  return {env_or("COLLIDE_PEER_PYTHON", "python3"), env_or("COLLIDE_PEER_DEVICE", "cuda"), dir};
}

PeerProbe probe_python_peer(const PythonPeer& peer, const PeerEnvironment& env) {
  static std::map<std::string, PeerProbe> probed;
  const std::string key = peer.name + "\n" + env.python + "\n" + env.device + "\n" + env.dir;
  if (const auto it = probed.find(key); it != probed.end()) return it->second;
  PeerProbe probe;
  const ScratchDir scratch;
  const int status = run_program(peer, env, {"--probe", "--device", env.device, "--out", scratch / "probe"},
                                 scratch / "log");
  std::ifstream in(scratch / "probe");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> w = words_of(line);
  if (status == 0 && w.size() == 4 && w[0] == "peer" && w[1] == peer.name) {
    probe.runs = true;
    probe.version = w[2];
    probe.device = w[3];
  } else {
    probe.reason = status == 127 ? env.python + " cannot be run (set COLLIDE_PEER_PYTHON)"
                                 : env.python + " " + peer.program + ": " + last_line_of(scratch / "log");
  }
  return probed[key] = probe;
}

PeerAnswer parse_peer_answer(std::istream& in, const std::string& source, std::size_t objects) {
  AnswerReader r(in, source);
  PeerAnswer a;
  if (r.record("collide-peer", 1, "collide-peer 1")[1] != "1") r.fail("expected 'collide-peer 1' (format 1)");
  const std::vector<std::string> peer = r.record("peer", 4, "peer <name> <version> <device> <precision>");
  a.name = peer[1];
  a.version = peer[2];
  a.device = peer[3];
  a.precision = peer[4];
  const uint64_t frames = r.count(r.record("frames", 1, "frames <count>")[1], "the frame count");
  for (uint64_t f = 0; f < frames; ++f) {
    const std::string expected = "frame " + std::to_string(f) + " <pairs>";
    const std::vector<std::string> w = r.record("frame", 2, expected);
    if (r.count(w[1], "the frame number") != f) r.fail("expected '" + expected + "'");
    const uint64_t pairs = r.count(w[2], "the pair count");
    std::vector<Pair>& out = a.frames.emplace_back();
    for (uint64_t p = 0; p < pairs; ++p) {
      const std::vector<std::string> ij = r.next("<i> <j>");
      if (ij.size() != 2)
        r.fail("expected pair " + std::to_string(p + 1) + " of " + std::to_string(pairs) + " as '<i> <j>'");
      const uint64_t i = r.count(ij[0], "the object id"), j = r.count(ij[1], "the object id");
      if (i >= j || j >= objects) r.fail("a pair must be two object ids i < j below " + std::to_string(objects));
      const Pair pair{uint32_t(i), uint32_t(j)};
      if (!out.empty() && !(out.back() < pair)) r.fail("the pairs of a frame must be sorted, each once");
      out.push_back(pair);
    }
  }
  const uint64_t timed = r.count(r.record("timed", 1, "timed <count>")[1], "the timed frame count");
  for (uint64_t t = 0; t < timed; ++t) {
    const std::string word = r.record("time", 1, "time <seconds>")[1];
    char* end = nullptr;
    const double seconds = std::strtod(word.c_str(), &end);
    if (end != word.c_str() + word.size() || !std::isfinite(seconds) || seconds <= 0)
      r.fail("a frame's time must be a positive number of seconds");
    a.seconds.push_back(seconds);
  }
  r.record("end", 0, "end");
  r.expect_end();
  return a;
}

PeerAnswer run_python_peer(const PythonPeer& peer, const PeerEnvironment& env, const Replay& replay,
                           Precision precision, std::size_t timed) {
  if (std::find(peer.precisions.begin(), peer.precisions.end(), precision) == peer.precisions.end())
    throw UnsupportedError(peer.name + " does not compute in " + std::string(to_string(precision)));
  const ScratchDir scratch;
  const std::size_t objects = replay.geometry.object_count();
  write_vcollide_meshes(scratch / "mesh.inp", replay.geometry);
  write_vcollide_poses(scratch / "scene.poses", replay.poses, objects);
  const std::string answer = scratch / "answer", log = scratch / "log";
  const int status = run_program(peer, env,
                                 {"--mesh", scratch / "mesh.inp", "--poses", scratch / "scene.poses", "--objects",
                                  std::to_string(objects), "--precision", std::string(to_string(precision)), "--device",
                                  env.device, "--timed", std::to_string(timed), "--out", answer},
                                 log);
  if (status != 0)
    throw std::runtime_error("the " + peer.name + " peer failed (" +
                             (status < 0 ? std::string("no exit") : "exit " + std::to_string(status)) +
                             "): " + last_line_of(log));
  {
    // What the program warns of (a frame it could not capture as a graph) reaches the user.
    std::ifstream warnings(log);
    for (std::string line; std::getline(warnings, line);)
      if (line.find(" peer: warning: ") != std::string::npos) std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::ifstream in(answer);
  if (!in) throw InputError("the " + peer.name + " peer wrote no answer file");
  PeerAnswer a = parse_peer_answer(in, "the " + peer.name + " peer's answer", objects);
  const auto mismatch = [&](const std::string& what) {
    throw InputError("the " + peer.name + " peer's answer: " + what);
  };
  if (a.name != peer.name) mismatch("it names the peer '" + a.name + "'");
  if (a.precision != to_string(precision))
    mismatch("precision " + a.precision + ", asked for " + std::string(to_string(precision)));
  if (a.frames.size() != replay.frame_count())
    mismatch(std::to_string(a.frames.size()) + " frames, the scene has " + std::to_string(replay.frame_count()));
  if (a.seconds.size() != timed)
    mismatch(std::to_string(a.seconds.size()) + " timed frames, asked for " + std::to_string(timed));
  return a;
}

}  // namespace collide::bench
