#include "memory/mmr.h"

#include <algorithm>
#include <limits>

namespace sarad::memory {
namespace {

double dot(const float* a, const float* b, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += static_cast<double>(a[i]) * b[i];
  return s;
}

}  // namespace

std::vector<size_t> mmr_select(const float* query, const std::vector<const float*>& candidates, int dimension, size_t k,
                               double lambda) {
  const size_t n = candidates.size();
  std::vector<double> relevance(n), redundancy(n, -std::numeric_limits<double>::infinity());
  for (size_t i = 0; i < n; ++i) relevance[i] = dot(query, candidates[i], dimension);
  std::vector<size_t> picked;
  std::vector<bool> taken(n, false);
  while (picked.size() < std::min(k, n)) {
    size_t best = n;
    double best_score = -std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < n; ++i) {
      if (taken[i]) continue;
      const double score = picked.empty() ? relevance[i] : lambda * relevance[i] - (1 - lambda) * redundancy[i];
      if (score > best_score) {
        best_score = score;
        best = i;
      }
    }
    taken[best] = true;
    picked.push_back(best);
    for (size_t i = 0; i < n; ++i) {
      if (!taken[i]) redundancy[i] = std::max(redundancy[i], dot(candidates[i], candidates[best], dimension));
    }
  }
  return picked;
}

}  // namespace sarad::memory
