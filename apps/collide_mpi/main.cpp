// collide_mpi: `collide run` spread over MPI ranks. Space is cut into slabs along the sweep axis
// at object-count quantiles (distributed/slabs.hpp); each rank owns the objects whose box centre
// lies in its slab, receives as ghosts the objects of other slabs whose boxes reach into it, runs a
// broad and a narrow phase of the registry on both, and keeps the pairs the ownership rule gives it.
// Objects that move into another slab migrate to its rank; the slabs are recomputed when the
// ranks' counts drift apart. Rank 0 gathers the pairs and prints them exactly as `collide run`.
//
// Each rank reads the whole replay (the input is not distributed), but computes boxes and
// decides pairs only for the objects it holds.
#include <mpi.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <fstream>
#include <nlohmann/json.hpp>

#include "bench/bench.hpp"
#include "collide/error.hpp"
#include "collide/io.hpp"
#include "collide/stage.hpp"
#include "collide/timing.hpp"
#include "distributed/slabs.hpp"
#include "pipeline/pipeline.hpp"

namespace collide::distributed {
namespace {

void check(int rc, const char* call) {
  if (rc == MPI_SUCCESS) return;
  char text[MPI_MAX_ERROR_STRING];
  int length = 0;
  MPI_Error_string(rc, text, &length);
  throw std::runtime_error(std::string(call) + ": " + std::string(text, std::size_t(length)));
}

/// The collective calls the decomposition needs, on MPI_COMM_WORLD.
class Ranks {
 public:
  Ranks() {
    check(MPI_Comm_rank(MPI_COMM_WORLD, &rank_), "MPI_Comm_rank");
    check(MPI_Comm_size(MPI_COMM_WORLD, &size_), "MPI_Comm_size");
  }
  int rank() const { return rank_; }
  int size() const { return size_; }
  std::size_t slots() const { return std::size_t(size_); }

  std::vector<std::size_t> all_counts(std::size_t mine) const {
    unsigned long long m = mine;
    std::vector<unsigned long long> all(slots());
    check(MPI_Allgather(&m, 1, MPI_UNSIGNED_LONG_LONG, all.data(), 1, MPI_UNSIGNED_LONG_LONG, MPI_COMM_WORLD),
          "MPI_Allgather");
    return {all.begin(), all.end()};
  }

  std::vector<double> all_values(const std::vector<double>& mine) const {
    std::vector<int> counts(slots()), offsets(slots());
    const int n = int(mine.size());
    check(MPI_Allgather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Allgather");
    int total = 0;
    for (int r = 0; r < size_; ++r) offsets[std::size_t(r)] = std::exchange(total, total + counts[std::size_t(r)]);
    std::vector<double> all(static_cast<std::size_t>(total));
    check(MPI_Allgatherv(mine.data(), n, MPI_DOUBLE, all.data(), counts.data(), offsets.data(), MPI_DOUBLE,
                         MPI_COMM_WORLD),
          "MPI_Allgatherv");
    return all;
  }

  /// Sends to[r] to rank r; returns what every rank sent here, in rank order.
  std::vector<uint32_t> exchange(const std::vector<std::vector<uint32_t>>& to) const {
    std::vector<int> send_counts(slots()), send_offsets(slots()), recv_counts(slots()), recv_offsets(slots());
    std::vector<uint32_t> send;
    for (int r = 0; r < size_; ++r) {
      send_offsets[std::size_t(r)] = int(send.size());
      send_counts[std::size_t(r)] = int(to[std::size_t(r)].size());
      send.insert(send.end(), to[std::size_t(r)].begin(), to[std::size_t(r)].end());
    }
    check(MPI_Alltoall(send_counts.data(), 1, MPI_INT, recv_counts.data(), 1, MPI_INT, MPI_COMM_WORLD), "MPI_Alltoall");
    int total = 0;
    for (int r = 0; r < size_; ++r)
      recv_offsets[std::size_t(r)] = std::exchange(total, total + recv_counts[std::size_t(r)]);
    std::vector<uint32_t> received(static_cast<std::size_t>(total));
    check(MPI_Alltoallv(send.data(), send_counts.data(), send_offsets.data(), MPI_UINT32_T, received.data(),
                        recv_counts.data(), recv_offsets.data(), MPI_UINT32_T, MPI_COMM_WORLD),
          "MPI_Alltoallv");
    return received;
  }

  /// Every rank's values, concatenated on rank 0 (empty elsewhere).
  std::vector<uint32_t> gather(const std::vector<uint32_t>& mine) const {
    const int n = int(mine.size());
    std::vector<int> counts(slots()), offsets(slots());
    check(MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD), "MPI_Gather");
    int total = 0;
    for (int r = 0; r < size_; ++r) offsets[std::size_t(r)] = std::exchange(total, total + counts[std::size_t(r)]);
    std::vector<uint32_t> all(rank_ == 0 ? std::size_t(total) : 0);
    check(MPI_Gatherv(mine.data(), n, MPI_UINT32_T, all.data(), counts.data(), offsets.data(), MPI_UINT32_T, 0,
                      MPI_COMM_WORLD),
          "MPI_Gatherv");
    return all;
  }

 private:
  int rank_ = 0, size_ = 1;
};

struct Totals {
  std::size_t frames = 0, owned_min = SIZE_MAX, owned_max = 0, ghosts = 0, migrations = 0, rebalances = 0;
  double exchange_seconds = 0, detect_seconds = 0;
};

/// One rank's share of every frame.
class RankDetector {
 public:
  RankDetector(const Replay& replay, const PipelineConfig& config, const Ranks& ranks, int axis, double tolerance)
      : replay_(replay), ranks_(ranks), axis_(axis), tolerance_(tolerance),
        boxes_(replay.geometry, config.options.bounds), broad_(find_broad(config.broad).make(config.options)),
        narrow_(find_narrow(config.narrow).make(config.options)), slabs_(ranks.size()) {
    narrow_->prepare(replay.geometry);
    local_.meshes = replay.geometry.meshes;  // once: the broad phase reads meshes through it every frame
    // Before the first frame's slabs exist, objects are dealt round-robin.
    for (std::size_t i = std::size_t(ranks.rank()); i < replay.geometry.object_count(); i += std::size_t(ranks.size()))
      owned_.push_back(uint32_t(i));
  }

  /// This rank's colliding pairs of frame f (global ids), canonical.
  std::vector<Pair> frame(std::size_t f, Totals& totals) {
    const std::span<const Pose> poses = replay_.frame(f);
    auto start = std::chrono::steady_clock::now();
    // Each object's box once a frame, on its owner (and on each rank holding it as a ghost).
    owned_boxes_.clear();
    for (uint32_t id : owned_) owned_boxes_.push_back(boxes_.box_of(id, poses[id]));
    rebalance_if_needed(f == 0, totals);
    migrate(poses, totals);
    const std::vector<uint32_t> ghosts = send_ghosts();
    totals.exchange_seconds += seconds_since(start);
    start = std::chrono::steady_clock::now();

    // Owned and ghosts, as one local scene for the broad phase.
    std::vector<uint32_t> held = owned_;
    held.insert(held.end(), ghosts.begin(), ghosts.end());
    local_.object_mesh.clear();
    std::vector<Pose> local_poses;
    std::vector<Aabb> boxes = owned_boxes_;
    for (uint32_t id : ghosts) boxes.push_back(boxes_.box_of(id, poses[id]));
    for (uint32_t id : held) {
      local_.object_mesh.push_back(replay_.geometry.object_mesh[id]);
      local_poses.push_back(poses[id]);
    }
    broad_->prepare(local_);  // the set of objects changes from frame to frame
    broad_->find_pairs(local_poses, local_candidates_);
    candidates_.clear();
    for (const Pair& p : local_candidates_)
      if (pair_owner(slabs_, boxes[p.i], boxes[p.j], axis_) == ranks_.rank())
        candidates_.push_back(canonical_pair(held[p.i], held[p.j]));
    std::vector<Pair> hits;
    narrow_->collide(poses, candidates_, hits);
    totals.detect_seconds += seconds_since(start);
    totals.owned_min = std::min(totals.owned_min, owned_.size());
    totals.owned_max = std::max(totals.owned_max, owned_.size());
    totals.ghosts += ghosts.size();
    return hits;
  }

 private:
  void rebalance_if_needed(bool first, Totals& totals) {
    const std::vector<std::size_t> counts = ranks_.all_counts(owned_.size());
    if (!first && !needs_rebalance(counts, tolerance_)) return;
    // Each rank's regular sample of its positions; the quantiles of all samples cut the slabs.
    std::vector<double> positions;
    for (const Aabb& box : owned_boxes_) positions.push_back(position(box, axis_));
    slabs_ = Slabs::at_quantiles(ranks_.all_values(regular_sample(std::move(positions), 64)), ranks_.size());
    ++totals.rebalances;
  }

  void migrate(std::span<const Pose> poses, Totals& totals) {
    std::vector<std::vector<uint32_t>> leaving(std::size_t(ranks_.size()));
    std::vector<uint32_t> staying;
    std::vector<Aabb> staying_boxes;
    for (std::size_t k = 0; k < owned_.size(); ++k) {
      const int slab = slabs_.of(position(owned_boxes_[k], axis_));
      if (slab == ranks_.rank()) {
        staying.push_back(owned_[k]);
        staying_boxes.push_back(owned_boxes_[k]);
      } else {
        leaving[std::size_t(slab)].push_back(owned_[k]);
      }
    }
    const std::vector<uint32_t> arriving = ranks_.exchange(leaving);
    totals.migrations += arriving.size();
    owned_ = std::move(staying);
    owned_boxes_ = std::move(staying_boxes);
    for (uint32_t id : arriving) {
      owned_.push_back(id);
      owned_boxes_.push_back(boxes_.box_of(id, poses[id]));
    }
  }

  std::vector<uint32_t> send_ghosts() const {
    std::vector<std::vector<uint32_t>> copies(std::size_t(ranks_.size()));
    for (std::size_t k = 0; k < owned_.size(); ++k) {
      const auto [first, last] = slabs_.reach(owned_boxes_[k].lo[axis_], owned_boxes_[k].hi[axis_]);
      for (int s = first; s <= last; ++s)
        if (s != ranks_.rank()) copies[std::size_t(s)].push_back(owned_[k]);
    }
    return ranks_.exchange(copies);
  }

  const Replay& replay_;
  const Ranks& ranks_;
  int axis_;
  double tolerance_;
  BoxBuilder boxes_;
  std::unique_ptr<BroadPhase> broad_;
  std::unique_ptr<NarrowPhase> narrow_;
  Slabs slabs_;
  SceneGeometry local_;
  std::vector<uint32_t> owned_;
  std::vector<Aabb> owned_boxes_;  // this frame's box of each owned object, in owned_'s order
  std::vector<Pair> local_candidates_, candidates_;
};

struct Options {
  std::string mesh, trans;
  std::size_t objects = 0;
  PipelineConfig config;
  std::string precision = "double", bounds = "cube";
  int axis = 0;
  double tolerance = 0.1;
  int threads = 1;  ///< each rank's CPU strategies': the ranks are the run's parallelism
  bool quiet = false;
  std::string json;              ///< where rank 0 writes the run as a Google Benchmark result file
  std::string scene = "replay";  ///< the scene's name in that file
};

/// The run as one Google Benchmark entry (scripts/mpi_scaling merges several into results/), so
/// that the report reads it like every other result file.
void write_json(const Options& o, const Replay& replay, int ranks, double wall_seconds, const Totals& totals,
                std::size_t ghosts, std::size_t migrations, std::size_t owned_min, std::size_t owned_max) {
  const bench::Context c = bench::machine_context();
  const double frames = double(std::max<std::size_t>(totals.frames, 1));
  const std::string name = "mpi/scene:" + o.scene + "/N:" + std::to_string(o.objects) +
                           "/T:" + std::to_string(replay.geometry.meshes[0].size()) + "/broad:" + o.config.broad +
                           "/narrow:" + o.config.narrow + "/precision:" + o.precision +
                           "/ranks:" + std::to_string(ranks);
  const nlohmann::json doc{
      {"context",
       {{"suite", "mpi"},
        {"suite_description", "the detection over MPI ranks (collide_mpi): time a frame against the ranks"},
        {"cpu_model", c.cpu_model},
        {"build_type", c.build_type},
        {"commit", c.commit},
        {"gpu_name", "none"}}},
      {"benchmarks",
       {{{"name", name},
         {"run_type", "iteration"},
         {"real_time", 1e3 * wall_seconds / frames},
         {"time_unit", "ms"},
         {"frames", totals.frames},
         {"objects", o.objects},
         {"ranks", ranks},
         {"exchange_ms", 1e3 * totals.exchange_seconds / frames},
         {"detect_ms", 1e3 * totals.detect_seconds / frames},
         {"ghosts_per_frame", double(ghosts) / frames},
         {"migrations", migrations},
         {"rebalances", totals.rebalances},
         {"owned_min", owned_min},
         {"owned_max", owned_max}}}}};
  std::ofstream out(o.json);
  out << doc.dump(2) << "\n";
  if (!out) throw InputError(o.json + ": cannot write");
}

int run(const Options& o, const Ranks& ranks) {
  PipelineConfig config = o.config;
  config.options.precision = *parse_precision(o.precision);
  config.options.bounds = o.bounds == "tight" ? BoundsKind::Tight : BoundsKind::Cube;
  // The rank's broad phase restarts every frame (its objects change): it has no box to keep.
  config.options.keep_unmoved = false;
  config.options.values[threads_option().name] = std::to_string(o.threads);
  set_stage("reading %s and %s", o.mesh.c_str(), o.trans.c_str());
  const Replay replay = load_vcollide(o.mesh, o.trans, o.objects);
  // Poses are checked on every rank alike before any frame, so that no rank fails alone mid-run.
  check_replay_poses(replay, config.narrow, o.trans);
  RankDetector detector(replay, config, ranks, o.axis, o.tolerance);
  Totals totals;
  std::string out;
  check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier");
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t f = 0; f < replay.frame_count(); ++f) {
    set_stage("detecting frame %zu of %zu", f, replay.frame_count());
    const std::vector<Pair> mine = detector.frame(f, totals);
    std::vector<uint32_t> flat;
    for (const Pair& p : mine) flat.insert(flat.end(), {p.i, p.j});
    const std::vector<uint32_t> all = ranks.gather(flat);
    if (ranks.rank() != 0) continue;
    std::vector<Pair> pairs;
    for (std::size_t k = 0; k + 1 < all.size(); k += 2) pairs.push_back({all[k], all[k + 1]});
    std::sort(pairs.begin(), pairs.end());
    for (const Pair& p : pairs) out += std::to_string(f) + ' ' + std::to_string(p.i) + ' ' + std::to_string(p.j) + '\n';
    ++totals.frames;
  }
  const double wall_seconds = seconds_since(start);
  // Every rank's own figures, summed or bounded on rank 0.
  const std::vector<std::size_t> ghosts = ranks.all_counts(totals.ghosts), lows = ranks.all_counts(totals.owned_min),
                                 highs = ranks.all_counts(totals.owned_max),
                                 moves = ranks.all_counts(totals.migrations);
  if (ranks.rank() != 0) return 0;
  std::fputs(out.c_str(), stdout);
  const std::size_t owned_min = *std::min_element(lows.begin(), lows.end()),
                    owned_max = *std::max_element(highs.begin(), highs.end());
  std::size_t ghost_total = 0, migrations = 0;
  for (std::size_t g : ghosts) ghost_total += g;
  for (std::size_t m : moves) migrations += m;
  if (!o.json.empty())
    write_json(o, replay, ranks.size(), wall_seconds, totals, ghost_total, migrations, owned_min, owned_max);
  if (!o.quiet)
    std::fprintf(stderr,
                 "collide_mpi: %d ranks, %zu frames, %zu objects: owned per rank %zu to %zu, %zu ghosts a frame, "
                 "%zu rebalances, %zu migrations (the first frame's included; rank 0: %.3f ms a frame exchanging, %.3f "
                 "ms detecting)\n",
                 ranks.size(), totals.frames, o.objects, owned_min, owned_max,
                 ghost_total / std::max<std::size_t>(totals.frames, 1), totals.rebalances, migrations,
                 1e3 * totals.exchange_seconds / double(std::max<std::size_t>(totals.frames, 1)),
                 1e3 * totals.detect_seconds / double(std::max<std::size_t>(totals.frames, 1)));
  return 0;
}

}  // namespace
}  // namespace collide::distributed

int main(int argc, char** argv) {
  using namespace collide;
  using namespace collide::distributed;
  MPI_Init(&argc, &argv);
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);  // errors come back to check()
  int status = 0;
  {
    const Ranks ranks;
    Options o;
    o.config.broad = "cell-sweep";
    CLI::App app{"collide_mpi: collide run over MPI ranks (slabs along the sweep axis, ghosts, one owner a pair)"};
    app.add_option("--mesh", o.mesh, "V-Collide mesh file")->required();
    app.add_option("--trans", o.trans, "V-Collide transform file")->required();
    app.add_option("--objects", o.objects, "object count N")->required()->check(CLI::PositiveNumber);
    app.add_option("--broad", o.config.broad, "broad phase on each rank (it restarts every frame)")
        ->capture_default_str();
    app.add_option("--narrow", o.config.narrow, "narrow phase on each rank")->capture_default_str();
    app.add_option("--precision", o.precision, "narrow-phase arithmetic")
        ->check(CLI::IsMember({"float", "double", "exact", "conservative", "filtered"}))
        ->capture_default_str();
    app.add_option("--bounds", o.bounds, "box kind")->check(CLI::IsMember({"cube", "tight"}))->capture_default_str();
    app.add_option("--axis", o.axis, "the axis the slabs cut")->check(CLI::Range(0, 2))->capture_default_str();
    app.add_option("--rebalance", o.tolerance, "recompute the slabs when a rank holds this much over the mean")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--threads", o.threads,
                   "threads of each rank's CPU strategies (those that declare --threads), 0 for every hardware "
                   "thread; 1 by default, where the ranks share a machine's cores")
        ->check(CLI::Range(0, 1024))
        ->capture_default_str();
    app.add_flag("--quiet,-q", o.quiet, "no summary on stderr");
    app.add_option("--json", o.json, "rank 0 also writes the run's figures here (Google Benchmark's format)");
    app.add_option("--scene-name", o.scene, "the scene's name in --json")->capture_default_str();
    try {
      app.parse(argc, argv);
      find_broad(o.config.broad);
      find_narrow(o.config.narrow);
      status = run(o, ranks);
    } catch (const CLI::CallForHelp& e) {
      status = ranks.rank() == 0 ? app.exit(e) : 0;
    } catch (const CLI::ParseError& e) {
      if (ranks.rank() == 0) std::fprintf(stderr, "collide_mpi: error: %s (see collide_mpi --help)\n", e.what());
      status = 2;
    } catch (const std::bad_alloc&) {
      // Memory runs out on one rank, whose peers would wait for it in the next exchange: it says so
      // (one line, from fixed buffers) and ends them all.
      std::fprintf(stderr, "collide_mpi: error: rank %d: out of memory while %s\n", ranks.rank(), current_stage());
      MPI_Abort(MPI_COMM_WORLD, 3);
    } catch (const std::exception& e) {
      // Input and strategy errors are the same on every rank (each reads the whole input): one line, from rank 0.
      if (ranks.rank() == 0) std::fprintf(stderr, "collide_mpi: error: %s\n", e.what());
      status = 1;
    }
  }
  MPI_Finalize();
  return status;
}
