// The named policies, one registry: `sarad eval`, `sarad render`, `sarad
// collect`, the predictor's oracle and the experiment's evaluation make
// theirs here, by name (policy/policy.h is the concept; the CLI's flags for
// it are in apps/sarad/policy.h). Module train: the greedy policy reads run
// directories and checkpoints.
#pragma once

#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "policy/policy.h"
#include "render/recording.h"
#include "safety/shield.h"
#include "sim/config.h"

namespace sarad::train {

// The shield in front of an evaluated policy.
enum class ShieldUse { kOff, kAll };  // kAll: it screens every action of the policy

struct PolicyOptions {
  std::string run;         // run directory (its config and checkpoints)
  std::string checkpoint;  // default: the run's latest
  std::string policy = "greedy";  // a name of policy_names()
  std::string env = "sarad";      // preset when no run is given
  uint64_t seed = 1000000;        // random: its generator's seed (when it has none of its caller's)
  double epsilon = 0;             // greedy in policy_factory: the rate of uniform random actions
  // rule, mixed, llm's fallback, teacher: simulator lookahead [policy steps];
  // unset: RuleExpertOptions' (the teacher: its run's lookahead_steps).
  std::optional<int> lookahead;
  std::string memory;         // rule: a retrieval memory whose reflections override it (scene embedder)
  std::string llm;            // llm: the [llm] config of its server (the rule expert, `lookahead`, its fallback)
  bool reask = true;          // llm: one bounded re-ask after an unusable answer
  expert::PlannerOptions planner;  // planner: its horizon and budget
  ShieldUse shield = ShieldUse::kOff;
  std::string predictor;      // default: the run's [shield] predictor
  double threshold = -1;      // < 0: the run's [shield] threshold (annealed: where the checkpoint left it; 0.5 without a run)
};

struct PolicyName {
  const char* name;
  const char* doc;  // one line for help texts
};
// The registry's names, in order: greedy, rule, teacher, mixed, llm, planner, random, idle.
const std::vector<PolicyName>& policy_names();
// "greedy, rule, ..." for help texts and errors.
std::string policy_names_text();

struct DrivingPolicy {
  std::string name;    // "greedy", "rule+shield", ...
  sim::EnvConfig env;  // the run's env, or the preset
  std::unique_ptr<policy::Policy> policy;  // behind the shield when there is one
  std::shared_ptr<safety::Shield> shield;  // null without one
  std::string predictor;                   // the shield's predictor file
};

// Throws InputError naming the option on a bad policy, run or predictor.
DrivingPolicy make_driving_policy(const PolicyOptions& options);

// `sarad collect` and the predictor's oracle: one instance of the options'
// policy (no shield) per call, drawing from the caller's generator (greedy:
// a uniform random action at rate `epsilon`). Sets `env` to the run's env
// when the options name a run. Throws InputError as above, at once.
policy::Factory policy_factory(const PolicyOptions& options, sim::EnvConfig* env);

// One episode from reset(seed) under the policy, every frame recorded, each
// decision with the LLM expert's scene text of its state.
render::Recording record_driving_episode(DrivingPolicy& policy, uint64_t seed, const std::string& title);

}  // namespace sarad::train
