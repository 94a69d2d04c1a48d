// The retrieval memory in the expert's decisions.
//
// few_shots(): the k memories retrieved for a scene (MMR) as the LLM
// prompt's few-shot turns (stored question, stored answer; a reflection's
// answer carries its lesson). MemoryGuidedRuleExpert: the rule expert,
// except where a stored reflection lies within `override_distance` (cosine
// distance) of the scene; then that reflection's corrected action decides
// (source kMemory) when it is available.
#pragma once

#include <cstdint>
#include <vector>

#include "expert/prompt.h"
#include "expert/rule_expert.h"
#include "scene/embedder.h"
#include "memory/memory.h"

namespace sarad::expert {

struct GuidanceStats {
  int64_t retrievals = 0, overrides = 0;
  std::vector<double> latency_us;  // per retrieval (embedding included), this session
  std::string to_json() const;
};

class MemoryGuidance {
 public:
  // `memory` and `embedder` must outlive the guidance.
  MemoryGuidance(memory::Memory& memory, scene::Embedder& embedder, memory::RetrievalOptions options,
                 double override_distance);
  std::vector<FewShot> few_shots(const DecisionContext& context);
  // The corrected action of a stored reflection close to the scene.
  std::optional<int> override_action(const DecisionContext& context);
  std::vector<float> embed(const DecisionContext& context);
  const GuidanceStats& stats() const { return stats_; }

 private:
  memory::Memory& memory_;
  scene::Embedder& embedder_;
  memory::RetrievalOptions options_;
  double override_distance_;
  GuidanceStats stats_;
};

class MemoryGuidedRuleExpert : public Expert {
 public:
  MemoryGuidedRuleExpert(RuleExpertOptions rule, MemoryGuidance& guidance) : rule_(rule), guidance_(guidance) {}
  std::string name() const override { return "rule+memory"; }
  Decision decide(const DecisionContext& context) override;
  std::optional<Reflection> reflect(const CollisionContext& context) override { return rule_.reflect(context); }

 private:
  RuleExpert rule_;
  MemoryGuidance& guidance_;
};

}  // namespace sarad::expert
