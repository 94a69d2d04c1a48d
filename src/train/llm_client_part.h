// The LLM client of a training run (module train, a part: train/part.h),
// shared by the LLM expert and the openai embedder of the memory. No
// sections: its counts cover this session.
#pragma once

#include "llm/client.h"
#include "train/part.h"

namespace sarad::train {

class LlmClientPart : public Part {
 public:
  explicit LlmClientPart(const Run& run) : run_(run), client_(run.config.llm) {}

  llm::Client& client() { return client_; }

  void summary(nlohmann::json* out) const override;  // "llm"
  void log_totals() const override;

 private:
  const Run& run_;
  llm::Client client_;
};

}  // namespace sarad::train
