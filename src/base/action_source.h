// Who chose an action: the one vocabulary of the replay buffer (rl), the
// experts' decisions (expert), the shield's replacements (train, safety),
// the replay viewer (render) and the run files.
#pragma once

#include <cstdint>

namespace sarad {

enum class ActionSource : uint8_t {
  kAgent = 0,     // the trained policy (or the policy evaluated)
  kExpert = 1,    // the expert's own answer: the rule expert's rules or the LLM's answer
  kRandom = 2,    // exploration's uniform draw
  kShield = 3,    // the shield's replacement of a risky proposal
  kMemory = 4,    // a stored reflection's action (the memory-guided rule expert)
  kFallback = 5,  // the rule expert answering for an unusable LLM answer
};
inline constexpr int kNumActionSources = 6;

constexpr const char* action_source_name(ActionSource s) {
  switch (s) {
    case ActionSource::kAgent: return "agent";
    case ActionSource::kExpert: return "expert";
    case ActionSource::kRandom: return "random";
    case ActionSource::kShield: return "shield";
    case ActionSource::kMemory: return "memory";
    case ActionSource::kFallback: return "fallback";
  }
  return "?";
}

// The expert side decided: its own answer, a memory's, or its fallback.
constexpr bool is_expert(ActionSource s) {
  return s == ActionSource::kExpert || s == ActionSource::kMemory || s == ActionSource::kFallback;
}

}  // namespace sarad
