#include "expert/expert.h"

namespace sarad::expert {

const char* decision_source_name(DecisionSource s) {
  switch (s) {
    case DecisionSource::kRule: return "rule";
    case DecisionSource::kLlm: return "llm";
    case DecisionSource::kMemory: return "memory";
    case DecisionSource::kFallback: return "fallback";
  }
  return "?";
}

std::vector<Decision> Expert::decide_batch(const std::vector<DecisionContext>& contexts) {
  std::vector<Decision> out;
  out.reserve(contexts.size());
  for (const DecisionContext& c : contexts) out.push_back(decide(c));
  return out;
}

DecisionContext context_of(const sim::HighwayEnv& env, int64_t step) {
  DecisionContext c;
  c.config = &env.config();
  c.state = env.state();
  c.observation = env.observation();
  c.available = env.available_actions();
  c.step = step;
  return c;
}

}  // namespace sarad::expert
