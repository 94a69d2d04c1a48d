// The retrieval memory: one SQLite file (the source of truth) and an HNSW
// index beside it (FILE.hnsw + FILE.hnsw.json), a cache rebuilt from SQLite
// whenever it is missing, stale (row count or last id differ), of another
// embedder, or fails its checksum.
//
// SQLite runs in WAL mode with foreign keys on and a schema version table;
// writes go in batched transactions, so a killed writer loses at most the
// batch in flight and the file stays consistent. Several processes may read
// one memory while one writes. One Memory object is used by one thread.
// Any memory the project wrote opens: empty, partial, or killed mid-write.
//
// Errors: InputError for a file that is not a sarad memory or does not fit
// the request; EnvironmentError when SQLite or the file system fails (busy,
// locked, read-only, full, I/O), from every call.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "base/key_table.h"

namespace sarad::memory {

enum class Kind { kExperience, kReflection, kSeed };
const char* kind_name(Kind k);
Kind parse_kind(const std::string& text);  // throws InputError

struct Entry {
  int64_t id = 0;             // assigned on insert
  Kind kind = Kind::kExperience;
  std::string scene_text;
  std::vector<float> observation;
  int action = 1;             // the action taken; for a reflection the corrected one
  double reward = 0;
  bool collision = false;     // a collision followed within the horizon
  std::string lesson;
  std::string question;       // the prompt's user turn for this scene (a few-shot question)
  std::string answer;         // the assistant turn that chose `action`
  std::string run_id;
  int64_t env_step = 0;       // the run's step of the decision
  int64_t committed_step = 0; // the run's step when the row was written (resume drops later ones)
  double created = 0;         // unix time [s]
  std::vector<float> embedding;  // unit length, the memory's embedder
};

// One JSON object per entry (JSONL export/import, checkpoints).
std::string entry_to_json(const Entry& e, bool with_embedding);
Entry entry_from_json(const std::string& line);  // throws InputError

struct Hit {
  int64_t id = 0;
  double similarity = 0;  // cosine
};

struct RetrievalOptions {
  int k = 3;
  int fetch_k = 20;
  double lambda = 0.5;
  size_t exact_below = 1000;  // brute force while the memory is smaller
};

// The options' [memory] keys (exact_below is fixed).
inline const KeyTable<RetrievalOptions>& retrieval_keys() {
  using R = RetrievalOptions;
  static const KeyTable<R> keys = {
      whole_key<R>("k", [](auto& r) -> auto& { return r.k; }, 0, 64, "4", "entries retrieved per decision"),
      whole_key<R>("fetch_k", [](auto& r) -> auto& { return r.fetch_k; }, 1, 4096, "40", "HNSW candidates MMR selects from (at least k)"),
      real_key<R>("lambda", [](auto& r) -> auto& { return r.lambda; }, Range::kUnit, "0.7", "MMR's trade-off of relevance and diversity"),
  };
  return keys;
}

class Memory {
 public:
  // Opens or creates `path` for `embedder` vectors of `dimension`. Throws
  // InputError naming the file when it is not a sarad memory or holds
  // another embedder's vectors.
  Memory(const std::string& path, const std::string& embedder, int dimension);
  ~Memory();  // saves the index when it changed
  Memory(const Memory&) = delete;
  Memory& operator=(const Memory&) = delete;

  // The embedder and dimension of an existing memory file.
  static std::pair<std::string, int> embedder_of(const std::string& path);

  const std::string& path() const;
  size_t size() const;
  bool index_rebuilt() const;  // the index was rebuilt when opened

  // Inserts in one transaction and indexes; returns the new ids. Nothing of
  // the batch is stored when it throws (InputError on a wrong dimension).
  std::vector<int64_t> insert(const std::vector<Entry>& entries);
  // Deletes `run_id`'s entries committed after `step` (a resumed run
  // replays those steps).
  int64_t erase_after(const std::string& run_id, int64_t step);

  // MMR over fetch_k nearest candidates usable as examples (reflections,
  // seeds, and experiences without a collision); `exact` forces brute force.
  std::vector<Hit> retrieve(const std::vector<float>& query, const RetrievalOptions& options, bool exact = false) const;
  // The nearest reflection (exact search).
  std::optional<Hit> nearest_reflection(const std::vector<float>& query) const;
  // Plain nearest neighbours (every kind).
  std::vector<Hit> nearest(const std::vector<float>& query, size_t k, bool exact) const;

  Entry get(int64_t id) const;  // throws InputError when absent
  std::vector<int64_t> ids() const;
  std::string stats_json() const;  // counts by kind and action, embedder, dimension, index

  void rebuild_index();
  void save_index();  // atomically (temp file + rename)
  int integrity_check_failures() const;  // PRAGMA integrity_check rows other than "ok"

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sarad::memory
