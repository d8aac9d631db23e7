#pragma once
// The broad phases' yardstick in the benchmarks (built where CUDA is).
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

}  // namespace collide
