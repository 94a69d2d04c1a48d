// The one policy concept: a driver that decides an action for an env's
// current state and says where the decision came from. `sarad eval`,
// `sarad render`, the experiment's evaluation, `sarad collect`, the
// predictor's oracle and the Python package all drive through it; the
// shield is a decorator (safety/shielded_policy.h), the named policies one
// registry (train/policy_registry.h).
#pragma once

#include <functional>
#include <limits>
#include <memory>
#include <random>
#include <string>

#include "sim/highway_env.h"

namespace sarad::policy {

struct Decision {
  int action = sim::kIdle;  // the action to execute
  int proposed = -1;        // the inner policy's own action when a decorator replaced it, else -1
  // who decided: "agent", "expert", "memory", "fallback", "planner",
  // "shield", "random", "idle", "scripted", ...
  std::string source;
  double risk = std::numeric_limits<double>::quiet_NaN();  // predicted P(collision) of `proposed` (or `action`); NaN: none
  std::string note;  // the expert's rationale, the shield's reason; may be empty
};

// Not thread-safe: one instance per env (Factory makes more).
class Policy {
 public:
  virtual ~Policy() = default;
  virtual Decision decide(const sim::HighwayEnv& env) = 0;
  // The policy's own account as a JSON object, "" for none (the LLM
  // expert's decisions by source and latency, the planner's cost, ...).
  virtual std::string report() const { return ""; }
};

// Makes one policy instance per env. `rng`, when not null, is where the
// instance draws its random numbers (the caller's stream, shared with its
// own draws; it outlives the instance); when null the instance seeds its
// own generator from the policy's options.
using Factory = std::function<std::unique_ptr<Policy>(std::mt19937_64* rng)>;

}  // namespace sarad::policy
