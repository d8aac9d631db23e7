#include "slabs.hpp"

#include <algorithm>

namespace collide::distributed {

Slabs Slabs::at_quantiles(std::vector<double> sample, int count) {
  Slabs slabs(count);
  std::sort(sample.begin(), sample.end());
  if (sample.empty() || count < 2) return slabs;
  for (int s = 1; s < count; ++s)
    slabs.boundaries_.push_back(sample[sample.size() * std::size_t(s) / std::size_t(count)]);
  return slabs;
}

int Slabs::of(double x) const {
  return int(std::upper_bound(boundaries_.begin(), boundaries_.end(), x) - boundaries_.begin());
}

bool needs_rebalance(std::span<const std::size_t> counts, double tolerance) {
  std::size_t total = 0, most = 0;
  for (std::size_t c : counts) {
    total += c;
    most = std::max(most, c);
  }
  if (counts.empty() || total == 0) return false;
  return double(most) > (1 + tolerance) * double(total) / double(counts.size());
}

std::vector<double> regular_sample(std::vector<double> values, std::size_t k) {
  std::sort(values.begin(), values.end());
  if (values.size() <= k) return values;
  std::vector<double> sample;
  sample.reserve(k);
  for (std::size_t i = 0; i < k; ++i) sample.push_back(values[(2 * i + 1) * values.size() / (2 * k)]);
  return sample;
}

}  // namespace collide::distributed
