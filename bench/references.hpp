#pragma once
// The yardsticks of the benchmarks, measured in the same run as the cases (built where CUDA is):
// what the card's sort and bus allow.
#include <cstddef>
#include <cstdint>
#include <memory>

namespace collide {

/// A bare CUB radix sort of n (key, value) pairs, the broad phase's yardstick in the benchmarks.
class CubSortReference {
 public:
  explicit CubSortReference(uint32_t n);
  ~CubSortReference();
  /// Sorts once; returns the device time in seconds (CUDA events).
  double run();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// A bare upload of n poses (the device's layout) from pinned memory, the yardstick of a replayed
/// frame: its poses cannot reach the device faster.
class PoseUploadReference {
 public:
  explicit PoseUploadReference(uint32_t n);
  ~PoseUploadReference();
  /// Uploads once; returns the device time in seconds (CUDA events).
  double run();
  /// Bytes one upload moves.
  std::size_t bytes() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace collide
