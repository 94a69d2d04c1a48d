#include "expert/memory_guidance.h"

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>

#include "base/quantile.h"
#include "scene/scene_text.h"

namespace sarad::expert {
namespace {

double microseconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

std::string GuidanceStats::to_json() const {
  return nlohmann::json{{"retrievals", retrievals},
                        {"overrides", overrides},
                        {"retrieval_latency_us_p50", quantile(latency_us, 0.5)},
                        {"retrieval_latency_us_p95", quantile(latency_us, 0.95)}}
      .dump();
}

MemoryGuidance::MemoryGuidance(memory::Memory& memory, scene::Embedder& embedder, memory::RetrievalOptions options,
                               double override_distance)
    : memory_(memory), embedder_(embedder), options_(options), override_distance_(override_distance) {}

std::vector<float> MemoryGuidance::embed(const DecisionContext& c) {
  return embedder_.embed({{c.config, &c.state, scene::scene_text(*c.config, c.state, c.available)}}).front();
}

std::vector<FewShot> MemoryGuidance::few_shots(const DecisionContext& context) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<FewShot> shots;
  for (const memory::Hit& hit : memory_.retrieve(embed(context), options_)) {
    const memory::Entry e = memory_.get(hit.id);
    shots.push_back({e.question, e.answer});
  }
  ++stats_.retrievals;
  stats_.latency_us.push_back(microseconds_since(start));
  return shots;
}

std::optional<int> MemoryGuidance::override_action(const DecisionContext& context) {
  const auto start = std::chrono::steady_clock::now();
  const std::optional<memory::Hit> hit = memory_.nearest_reflection(embed(context));
  ++stats_.retrievals;
  stats_.latency_us.push_back(microseconds_since(start));
  if (!hit || 1 - hit->similarity > override_distance_) return std::nullopt;
  const int action = memory_.get(hit->id).action;
  if (!context.available.contains(action)) return std::nullopt;
  ++stats_.overrides;
  return action;
}

Decision MemoryGuidedRuleExpert::decide(const DecisionContext& context) {
  if (const std::optional<int> action = guidance_.override_action(context)) {
    Decision d;
    d.action = *action;
    d.source = ActionSource::kMemory;
    d.rationale = "a stored reflection on a close scene";
    return d;
  }
  return rule_.decide(context);
}

}  // namespace sarad::expert
