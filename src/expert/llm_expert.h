// LlmExpert: decisions by a language model over the OpenAI-compatible API.
//
// Per decision: scene text -> prompt (few-shot turns from the memory, when
// one is attached) -> chat completion -> parse -> check against the
// available actions. A failed parse gets at most one bounded re-ask; what
// still fails, and every failed call, falls back to the RuleExpert with the
// reason recorded in the Decision. Batches submit every prompt at once, so
// up to the client's max_in_flight calls overlap. Fatal server errors (key,
// model, quota; three refused requests in a row) throw llm::Failure: the
// run must stop. Answers are deterministic only as far as the server is
// (temperature 0, seed; the response cache makes reruns exact).
#pragma once

#include <functional>
#include <memory>

#include "expert/expert.h"
#include "expert/prompt.h"
#include "expert/rule_expert.h"

namespace sarad::llm {
class Client;
}

namespace sarad::expert {

struct LlmExpertOptions {
  bool reask = true;           // one bounded re-ask after an unusable answer
  int reask_max_tokens = 16;   // the re-ask wants the id line only
};

// The few-shot turns for a decision (the memory issue plugs retrieval in).
using FewShotSource = std::function<std::vector<FewShot>(const DecisionContext&)>;

class LlmExpert : public Expert {
 public:
  // `client` must outlive the expert.
  LlmExpert(llm::Client& client, RuleExpertOptions fallback, LlmExpertOptions options = {});
  ~LlmExpert() override;

  std::string name() const override { return "llm"; }
  Decision decide(const DecisionContext& context) override;
  std::vector<Decision> decide_batch(const std::vector<DecisionContext>& contexts) override;
  // Asks the model for the cause, a lesson and a corrected action for the
  // decisive frame (the last one whose action was not SLOWER); the rule
  // expert's counterfactual search when the model's answer is unusable
  // (source kFallback).
  std::optional<Reflection> reflect(const CollisionContext& context) override;

  void set_few_shots(FewShotSource source) { few_shots_ = std::move(source); }

 private:
  Decision fallback(const DecisionContext& context, const std::string& reason);
  // A chat request; with an [llm] response_format other than "off" it asks for
  // {"action": an available id, text_field: ...}.
  llm::ChatRequest request(std::vector<llm::Message> messages, std::optional<int> max_tokens,
                           const sim::AvailableActions& available, const char* text_field) const;

  llm::Client& client_;
  RuleExpert rule_;
  LlmExpertOptions options_;
  FewShotSource few_shots_;
  int consecutive_refusals_ = 0;  // HTTP 400s in a row
  std::unique_ptr<sim::HighwayEnv> scratch_;  // available actions of past frames
};

// The chat turns of a reflection on `context`'s crash; `decisive` indexes
// its frames (exposed for tests and for the memory).
std::vector<llm::Message> reflection_prompt(const CollisionContext& context, int decisive);
// The decisive frame: the last whose action was not SLOWER (else the last).
int decisive_frame(const CollisionContext& context);

}  // namespace sarad::expert
