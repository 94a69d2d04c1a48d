// Experts: drivers whose decisions replace random exploration.
//
// An Expert decides an action for a traffic situation and, after a crash,
// reflects on it: which earlier action should have been taken instead. The
// embedded RuleExpert needs no network; the LLM expert (llm module) speaks
// the OpenAI API. Contexts are self-contained copies, so decisions for
// several envs can be batched or run on other threads.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "base/action_source.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "sim/vehicle.h"

namespace sarad::expert {


struct DecisionContext {
  const sim::EnvConfig* config = nullptr;  // the env's config (lives as long as the env)
  sim::EnvState state;                     // the situation, complete
  std::vector<float> observation;          // the agent's view of it
  sim::AvailableActions available;
  int64_t step = 0;                        // env step of the decision
};

struct Decision {
  int action = sim::kIdle;
  ActionSource source = ActionSource::kExpert;  // kExpert, kMemory or kFallback
  std::string rationale;
  // How an LLM decision came about (empty / zero for the rule expert).
  std::string prompt_hash;     // SHA-256 prefix of the messages
  std::string parse_mode;      // parse_mode_name() of the answer used
  std::string fallback_reason; // why the LLM's answer was not used (source kFallback)
  bool reasked = false;        // a second, bounded question was needed
  double latency_s = 0;        // LLM time of the decision
  // The expert's value of each action id (one per discrete env action), when it
  // has values: the planner's best discounted reward found after taking it
  // (an unavailable action, which drives as IDLE, has IDLE's). Empty otherwise.
  std::vector<double> action_values;
};

// Counts of decisions by source, parse mode and fallback reason.
struct DecisionTally {
  std::map<std::string, int64_t> by_source, by_parse_mode, fallback_reasons;
  int64_t decisions = 0, reasks = 0;
  void add(const Decision& d);
  std::string to_json() const;
  static DecisionTally from_json(const std::string& text);  // throws CorruptData
};

struct CollisionContext {
  const sim::EnvConfig* config = nullptr;
  // The states at the start of the last policy steps, oldest first, and the
  // action executed from each; the last one ended in the crash.
  std::vector<sim::EnvState> frames;
  std::vector<int> actions;
};

struct Reflection {
  int frame = 0;             // index into CollisionContext::frames of the decisive state
  int corrected_action = sim::kIdle;
  std::string lesson;        // one sentence for the memory
  // kExpert: the expert's own reflection; kFallback: the LLM's answer was
  // unusable and the rule expert's counterfactual search answered instead
  ActionSource source = ActionSource::kExpert;
};

class Expert {
 public:
  virtual ~Expert() = default;
  virtual std::string name() const = 0;
  virtual Decision decide(const DecisionContext& context) = 0;
  // Decisions for several envs; experts that batch requests override it.
  virtual std::vector<Decision> decide_batch(const std::vector<DecisionContext>& contexts);
  // std::nullopt when nothing would have avoided the crash (or the
  // correction equals the crash action).
  virtual std::optional<Reflection> reflect(const CollisionContext& context) = 0;
};

// A context for the env's current state.
DecisionContext context_of(const sim::HighwayEnv& env, int64_t step);

}  // namespace sarad::expert
