#include <algorithm>
#include <cub/device/device_radix_sort.cuh>

#include "gpu_broad_phase.cuh"

namespace collide::gpu {

void KeySortPhase::reserve_keys(uint32_t n, int key_bits) {
  key_bits_ = key_bits;
  keys_.reserve(n);
  ids_.reserve(n);
  keys_alt_.reserve(n);
  ids_alt_.reserve(n);
  extent_.reserve(1);
  // Zeroed once: an extent with a plan (the cell sweep's) leaves it zeroed for the next frame.
  COLLIDE_CUDA_CHECK(cudaMemset(extent_.data(), 0, sizeof(ReducedExtent)));
  COLLIDE_CUDA_CHECK(cudaDeviceSynchronize());  // before any frame, on whatever stream it runs
  COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, sort_temp_bytes_, keys_.data(), keys_alt_.data(),
                                                     ids_.data(), ids_alt_.data(), n, 0, key_bits_, stream_));
  sort_temp_.reserve(std::max<std::size_t>(sort_temp_bytes_, 1));
  radix_operations_.reset();
}

void KeySortPhase::radix_sort(uint32_t n) {
  const auto queue_sort = [&] {
    COLLIDE_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(sort_temp_.data(), sort_temp_bytes_, keys_.data(),
                                                       keys_alt_.data(), ids_.data(), ids_alt_.data(), n, 0, key_bits_,
                                                       stream_));
  };
  // CUB decides how many kernels a sort takes; capturing one (without running it) counts them.
  if (!radix_operations_) radix_operations_ = count_operations(stream_, queue_sort);
  queue_sort();
  tally_.add(*radix_operations_);
  keys_.swap(keys_alt_);
  ids_.swap(ids_alt_);
}

}  // namespace collide::gpu
