// Quantiles of a sample (latency percentiles in the run summaries).
#pragma once

#include <algorithm>
#include <vector>

namespace sarad {

// The nearest-rank q-quantile (0 <= q <= 1) of `values`; 0 for none.
inline double quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const auto k = static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1) + 0.5);
  std::nth_element(values.begin(), values.begin() + k, values.end());
  return values[static_cast<size_t>(k)];
}

}  // namespace sarad
