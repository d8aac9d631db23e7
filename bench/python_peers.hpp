#pragma once
// The peers that are Python programs (bench/peers/): GPU libraries whose own language is Python
// (NVIDIA Warp, Newton). The harness writes the scene as `collide generate` does, runs the program on it,
// reads back its pairs a frame and its frame times, and checks the pairs against the oracle as for
// every peer. Where the program cannot run here (no interpreter, the library not importable, no
// device), its rows are skipped with the reason the program gave.
#include <cstddef>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "collide/precision.hpp"
#include "collide/scene.hpp"

namespace collide::bench {

/// A Python peer: its name (the rows' broad and narrow phase), its program under the peers folder
/// and that program's own arguments, the precisions it computes in, and the most objects it is run
/// on (0: any).
struct PythonPeer {
  std::string name, program;
  std::vector<std::string> args;
  std::vector<Precision> precisions;
  std::size_t max_objects = 0;
  std::string why_max_objects = {};
};
const std::vector<PythonPeer>& python_peers();
/// Throws UnsupportedError for an unknown name.
const PythonPeer& find_python_peer(const std::string& name);

/// Where the programs are run from: COLLIDE_PEER_PYTHON (default python3), COLLIDE_PEER_DEVICE (the
/// library's device name, default cuda), COLLIDE_PEER_DIR (default: share/collide-lab/peers beside
/// an installed `collide`, else the source tree's bench/peers).
struct PeerEnvironment {
  std::string python, device, dir;
};
PeerEnvironment peer_environment();

/// What a peer's probe found: its version and device where it runs here, else why not.
struct PeerProbe {
  bool runs = false;
  std::string version, device, reason;
};
/// Runs the program's probe once a process for each peer and environment.
PeerProbe probe_python_peer(const PythonPeer& peer, const PeerEnvironment& env);

/// A peer's answer file (format: bench/peers/peer_files.py).
struct PeerAnswer {
  std::string name, version, device, precision;
  std::vector<std::vector<Pair>> frames;  ///< each frame's pairs, canonical and sorted
  std::vector<double> seconds;            ///< each timed frame
};
/// Throws InputError, one line naming `source`, the line and what was wrong, on any departure from
/// the format: a missing or extra record, a count that does not match, a pair out of order or out
/// of range (`objects`), a time that is no positive number.
PeerAnswer parse_peer_answer(std::istream& in, const std::string& source, std::size_t objects);

/// Writes the replay under a fresh temporary folder, runs the peer on it in `precision` (float or
/// double) with `timed` frames timed, and returns its answer, checked to have the replay's frames
/// and `timed` times. Throws std::runtime_error with the program's last line where it fails.
PeerAnswer run_python_peer(const PythonPeer& peer, const PeerEnvironment& env, const Replay& replay,
                           Precision precision, std::size_t timed);

}  // namespace collide::bench
