// The expert stage of a training run (module train, a part: train/part.h):
// epsilon-expert exploration. The turns the learner leaves to the expert
// (source kExpert) are asked in one batch; the answers become the round's
// expert calls (for the memory writer and the imitation learner), are
// counted in the tally and, with llm.decision_log, logged to
// decisions.jsonl. Its section: "expert.v1.tally".
#pragma once

#include <memory>

#include "expert/expert.h"
#include "train/env_driver.h"
#include "train/part.h"

namespace sarad::llm {
class Client;
}
namespace sarad::expert {
class MemoryGuidance;
}

namespace sarad::train {

class ExpertStage : public Part {
 public:
  // run.config's expert: the LLM's (over `llm`) or the rules, consulting
  // `guidance` when there is one (either may be null; both must outlive
  // this part).
  ExpertStage(const Run& run, EnvDriver& envs, llm::Client* llm, expert::MemoryGuidance* guidance);

  expert::Expert& expert() { return *expert_; }
  int64_t decisions() const { return tally_.decisions; }

  void before_step(Round* round) override;
  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "expert"
  void log_totals() const override;

 private:
  const Run& run_;
  EnvDriver& envs_;
  const bool logs_decisions_;
  std::unique_ptr<expert::Expert> expert_;
  expert::DecisionTally tally_;
};

}  // namespace sarad::train
