// Quantiles with one rank rule for every figure of the project (tests, benchmarks, metrics.json,
// side.json): the nearest rank, the ceil(q n)-th smallest value (q = 0.5 of {1, 2, 3, 4} is 2,
// q = 0.99 of 100 values the 99th, q = 1 the maximum).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <vector>

namespace teleop {

/// The q-quantile (0 <= q <= 1) of `values`; NaN when there are none. NaNs among the values are
/// left out. Sorts a copy.
inline double quantile(std::vector<double> values, double q) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }),
               values.end());
  if (values.empty()) return NAN;
  std::sort(values.begin(), values.end());
  const auto n = values.size();
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(n)));
  return values[std::min(n - 1, rank > 0 ? rank - 1 : 0)];
}

struct Percentiles {
  double p50 = NAN, p99 = NAN, max = NAN;  ///< NaN (null in JSON) when there was nothing
};

inline Percentiles percentiles(const std::vector<double>& values) {
  return {quantile(values, 0.5), quantile(values, 0.99), quantile(values, 1.0)};
}

}  // namespace teleop
