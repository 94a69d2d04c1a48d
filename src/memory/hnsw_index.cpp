// The one translation unit that includes hnswlib.
#include "memory/hnsw_index.h"

#include <hnswlib/hnswlib.h>

#include <algorithm>
#include <stdexcept>
#include <unordered_map>

namespace sarad::memory {
namespace {

constexpr size_t kM = 16;
constexpr size_t kEfConstruction = 100;  // Chroma's default
// The least capacity of a graph: hnswlib sizes a loaded index by its element
// count, which for an empty one is 0, and doubling 0 frees its buffers.
constexpr size_t kMinCapacity = 16;

}  // namespace

struct HnswIndex::Impl {
  explicit Impl(int dimension) : space(static_cast<size_t>(dimension)) {}
  hnswlib::InnerProductSpace space;
  std::unique_ptr<hnswlib::HierarchicalNSW<float>> graph;
  std::unordered_map<int64_t, const float*> data;  // label -> the graph's copy of its vector

  void index_data() {
    data.clear();
    for (size_t i = 0; i < graph->cur_element_count; ++i) {
      const auto id = static_cast<hnswlib::tableint>(i);
      if (graph->isMarkedDeleted(id)) continue;
      data[static_cast<int64_t>(graph->getExternalLabel(id))] = reinterpret_cast<const float*>(graph->getDataByInternalId(id));
    }
  }
};

HnswIndex::HnswIndex(int dimension, size_t capacity) : impl_(std::make_unique<Impl>(dimension)), dimension_(dimension) {
  impl_->graph = std::make_unique<hnswlib::HierarchicalNSW<float>>(&impl_->space, std::max(capacity, kMinCapacity), kM,
                                                                  kEfConstruction, 100);
}

HnswIndex::~HnswIndex() = default;

std::unique_ptr<HnswIndex> HnswIndex::load(const std::string& path, int dimension) {
  auto index = std::make_unique<HnswIndex>(dimension, kMinCapacity);
  // capacity: kMinCapacity, or the saved one when the index holds more
  index->impl_->graph =
      std::make_unique<hnswlib::HierarchicalNSW<float>>(&index->impl_->space, path, false, kMinCapacity);
  if (index->impl_->graph->data_size_ != static_cast<size_t>(dimension) * sizeof(float))
    throw std::runtime_error("index of another dimension");
  index->impl_->index_data();
  return index;
}

void HnswIndex::save(const std::string& path) const { impl_->graph->saveIndex(path); }

size_t HnswIndex::size() const { return impl_->data.size(); }

void HnswIndex::add(int64_t label, const float* v) {
  hnswlib::HierarchicalNSW<float>& g = *impl_->graph;
  if (g.cur_element_count >= g.max_elements_) {
    g.resizeIndex(std::max(g.max_elements_ * 2, kMinCapacity));
    impl_->index_data();  // resizing moves the vectors
  }
  g.addPoint(v, static_cast<hnswlib::labeltype>(label));
  const hnswlib::tableint id = g.label_lookup_.at(static_cast<hnswlib::labeltype>(label));
  impl_->data[label] = reinterpret_cast<const float*>(g.getDataByInternalId(id));
}

Neighbours HnswIndex::search(const float* query, size_t k, size_t ef) const {
  Neighbours out;
  if (impl_->data.empty()) return out;
  impl_->graph->setEf(std::max(ef, k));  // not saved with the index: set per search
  auto heap = impl_->graph->searchKnn(query, std::min(k, impl_->data.size()));
  while (!heap.empty()) {  // furthest on top
    out.emplace_back(static_cast<int64_t>(heap.top().second), 1.0f - heap.top().first);
    heap.pop();
  }
  std::reverse(out.begin(), out.end());
  return out;
}

Neighbours HnswIndex::exact(const float* query, size_t k) const {
  Neighbours all;
  all.reserve(impl_->data.size());
  for (const auto& [label, v] : impl_->data) {
    float dot = 0;
    for (int d = 0; d < dimension_; ++d) dot += query[d] * v[d];
    all.emplace_back(label, dot);
  }
  const size_t n = std::min(k, all.size());
  std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n), all.end(), [](const auto& a, const auto& b) {
    return a.second > b.second || (a.second == b.second && a.first < b.first);
  });
  all.resize(n);
  return all;
}

const float* HnswIndex::vector(int64_t label) const {
  const auto it = impl_->data.find(label);
  return it == impl_->data.end() ? nullptr : it->second;
}

}  // namespace sarad::memory
