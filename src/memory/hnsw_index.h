// An HNSW index of unit vectors under inner product (hnswlib 0.6.2 behind a
// pimpl: the header defines non-inline functions, so exactly one .cpp may
// include it). Labels are the memory's row ids. Adding and searching must
// not overlap (the memory serialises them).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sarad::memory {

// (label, cosine similarity), most similar first.
using Neighbours = std::vector<std::pair<int64_t, float>>;

class HnswIndex {
 public:
  explicit HnswIndex(int dimension, size_t capacity = 1024);
  ~HnswIndex();
  // Throws std::runtime_error when the file is unreadable or of another dimension.
  static std::unique_ptr<HnswIndex> load(const std::string& path, int dimension);
  void save(const std::string& path) const;  // not atomic: callers write a temp file and rename

  int dimension() const { return dimension_; }
  size_t size() const;
  void add(int64_t label, const float* unit_vector);  // grows as needed
  Neighbours search(const float* query, size_t k, size_t ef) const;
  Neighbours exact(const float* query, size_t k) const;  // brute force over every vector
  const float* vector(int64_t label) const;  // nullptr when absent

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int dimension_;
};

}  // namespace sarad::memory
