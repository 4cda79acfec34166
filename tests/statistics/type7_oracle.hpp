#pragma once
// Slow type-7 percentile oracle (Hyndman & Fan 1996, numpy's default): the 1-based position 1 + (n - 1) p
// between the order statistics around it. The statistics tests check the kernels against it.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace breakup::test {

inline double type7_oracle(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const double position = 1.0 + static_cast<double>(values.size() - 1) * p;
  const auto lo = static_cast<std::size_t>(std::floor(position));
  const auto hi = static_cast<std::size_t>(std::ceil(position));
  return values[lo - 1] + (position - static_cast<double>(lo)) * (values[hi - 1] - values[lo - 1]);
}

}  // namespace breakup::test
