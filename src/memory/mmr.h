// Maximal marginal relevance (LangChain's max_marginal_relevance_search,
// spec llm-rag-safety.md s.3.2) over unit vectors: first the candidate most
// similar to the query, then repeatedly the one maximising
// lambda * cos(q, d) - (1 - lambda) * max over the picked of cos(d, p).
#pragma once

#include <cstddef>
#include <vector>

namespace sarad::memory {

// Indices into `candidates` in selection order (not LangChain's distance order).
std::vector<size_t> mmr_select(const float* query, const std::vector<const float*>& candidates, int dimension, size_t k,
                               double lambda);

}  // namespace sarad::memory
