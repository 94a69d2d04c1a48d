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
// As a part of the run (train/part.h) it takes the round's expert decisions
// and every env's step; its sections are "memory_writer.v1.{counts,pending,rng}".
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "base/blob_file.h"
#include "expert/expert.h"
#include "train/config.h"
#include "train/counts.h"
#include "train/part.h"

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

class MemoryWriter : public Part {
 public:
  static constexpr int kOutcomeHorizon = 3;     // policy steps whose collision marks an entry
  static constexpr size_t kWriteBatch = 64;     // entries per write transaction

  // Opens run.config.memory's memory for its n_envs envs; `llm` serves the
  // openai embedder (may be null otherwise). Rows are tagged with the run
  // directory's path ("" without one); a failed write is logged to train.log.
  MemoryWriter(const Run& run, llm::Client* llm);
  ~MemoryWriter() override;

  expert::MemoryGuidance& guidance() { return *guidance_; }

  // A reflection's corrected entry for the scene of `context`, written at once.
  void reflected(const expert::DecisionContext& context, const expert::Reflection& r);

  // The expert decisions of the round (the LLM's text, "" for the rules).
  void before_step(Round* round) override;
  // Env `env`'s step: entries wait for its outcome.
  void after_step(Round* round, size_t env) override;
  // A session not interrupted: entries still waiting are written with what is known.
  void finish() override;
  // Writes the waiting batch and the index (a checkpoint follows), then its sections.
  void save(Sections* sections) override;
  // Drops this run's rows committed after the loaded step (run.counts.step,
  // which the loop restores first).
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "memory"

 private:
  memory::Entry entry_of(const expert::DecisionContext& c, int action, const std::string& answer) const;
  void flush();

  const Run& run_;
  const TrainConfig& config_;
  std::unique_ptr<scene::Embedder> embedder_;
  std::unique_ptr<memory::Memory> memory_;
  std::unique_ptr<expert::MemoryGuidance> guidance_;
  std::string run_id_;
  std::mt19937_64 rng_;
  MemoryWriterCounts counts_;
  struct Waiting;
  std::vector<Waiting> envs_;              // per env: this step's decision, entries waiting for their outcome
  std::vector<memory::Entry> batch_;       // decided, not yet written
};

}  // namespace sarad::train
