// The training run's writer of the retrieval memory (module train): the
// paper's 20 % rule, entries waiting for their outcome, reflections, and
// batched writes. It owns the memory, its embedder and the guidance the
// experts consult.
//
// A collision-free expert step is kept with probability memory_write_prob
// and written once its outcome over the next kOutcomeHorizon policy steps is
// known (or its episode ends); a reflection is written at once. Writes go in
// batches of kWriteBatch entries per transaction; a failed write is counted
// and logged, never fatal. Entries still waiting at a checkpoint travel in
// it; rows a killed run wrote after its checkpoint are dropped on resume.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "base/blob_file.h"
#include "expert/expert.h"
#include "train/config.h"

#include "memory/memory.h"

namespace sarad::llm {
class Client;
}
namespace sarad::scene {
class Embedder;
}
namespace sarad::expert {
class MemoryGuidance;
}

namespace sarad::train {

// Every count of the writer; saved whole in checkpoints.
struct MemoryWriterCounts {
  int64_t size_at_start = 0, candidates = 0, writes = 0, reflections = 0, failures = 0;
};

class MemoryWriter {
 public:
  static constexpr int kOutcomeHorizon = 3;     // policy steps whose collision marks an entry
  static constexpr size_t kWriteBatch = 64;     // entries per write transaction

  // Opens config.memory's memory for `n_envs` envs; `llm` serves the openai
  // embedder (may be null otherwise); `run_id` tags the rows ("" without a
  // run directory); `log` gets one line per failed write.
  MemoryWriter(const TrainConfig& config, llm::Client* llm, int n_envs, std::string run_id,
               std::function<void(const std::string&)> log);
  ~MemoryWriter();

  expert::MemoryGuidance& guidance() { return *guidance_; }

  // The expert decided env `env`'s step from `context` (`answer`: the LLM's text, "" for the rules).
  void decided(int env, const expert::DecisionContext& context, const std::string& answer);
  // Env `env` executed `action` (by `expert_acted`: the expert's own) and got `reward`, `crashed`; `episode_over` ends it.
  void stepped(int env, bool expert_acted, int action, double reward, bool crashed, bool episode_over, int64_t run_step);
  // A reflection's corrected entry for the scene of `context`, written at once.
  void reflected(const expert::DecisionContext& context, const expert::Reflection& r, int64_t run_step);
  // The run is over: entries still waiting are written with what is known.
  void finish(int64_t run_step);

  // Writes the waiting batch and the index (a checkpoint follows), then its sections.
  void save(Sections* sections, int64_t run_step);
  // REQUIRES: a fresh writer. Drops this run's rows committed after `run_step`.
  void load(const Sections& sections, int64_t run_step);

  std::string summary_json() const;  // the memory part of summary.json

 private:
  memory::Entry entry_of(const expert::DecisionContext& c, int action, const std::string& answer) const;
  void flush(int64_t run_step);

  const TrainConfig& config_;
  std::unique_ptr<scene::Embedder> embedder_;
  std::unique_ptr<memory::Memory> memory_;
  std::unique_ptr<expert::MemoryGuidance> guidance_;
  std::string run_id_;
  std::function<void(const std::string&)> log_;
  std::mt19937_64 rng_;
  MemoryWriterCounts counts_;
  struct Waiting;
  std::vector<Waiting> envs_;              // per env: this step's decision, entries waiting for their outcome
  std::vector<memory::Entry> batch_;       // decided, not yet written
};

}  // namespace sarad::train
