// The driving policies `sarad eval`, `sarad render` and the experiment's
// evaluation run: a run's greedy agent, the rule expert, the LLM expert
// alone, the oracle planner, random or idle, optionally behind the shield. (Module train: it reads run directories and
// checkpoints; the CLI's flags for it are in apps/sarad/policy.h.)
#pragma once

#include <functional>
#include <memory>
#include <string>

#include "expert/planner.h"
#include "expert/rule_expert.h"
#include "render/recording.h"
#include "safety/dataset.h"
#include "safety/shield.h"
#include "sim/config.h"
#include "sim/highway_env.h"
#include "train/evaluate.h"

namespace sarad::train {

struct PolicyOptions {
  std::string run;         // run directory (its config and checkpoints)
  std::string checkpoint;  // default: the run's latest
  std::string policy = "greedy";
  std::string env = "sarad";  // preset when no run is given
  uint64_t seed = 1000000;    // random: its generator's seed
  int lookahead = expert::RuleExpertOptions{}.lookahead_steps;  // rule: its simulator lookahead [policy steps]
  std::string memory;         // rule: a retrieval memory whose reflections override it (scene embedder)
  std::string llm;            // llm: the [llm] config of its server (the rule expert, `lookahead`, its fallback)
  bool reask = true;          // llm: one bounded re-ask after an unusable answer
  expert::PlannerOptions planner;  // planner: its horizon and budget
  std::string shield = "off"; // "off" or "all"
  std::string predictor;      // default: the run's [shield] predictor
  double threshold = -1;      // < 0: the run's [shield] threshold (annealed: where the checkpoint left it; 0.5 without a run)
};

struct DrivingPolicy {
  std::string name;    // "greedy", "rule+shield", ...
  sim::EnvConfig env;  // the run's env, or the preset
  // The decision for the env's state: action, source ("agent", "expert",
  // "memory", "shield", "random", "idle"), the shield's risk and reason.
  // Not thread-safe.
  std::function<render::StepNote(const sim::HighwayEnv&)> decide;
  std::shared_ptr<safety::Shield> shield;  // null without one
  std::string predictor;                   // the shield's predictor file
  // The policy's own account as a JSON object, "" for none: the llm
  // policy's decisions by source, parse mode and fallback reason, their
  // latency (p50, p95 [s]) and the client's counters; the planner's cost
  // per decision.
  std::function<std::string()> report;
};

// Throws InputError naming the option on a bad policy, run or predictor.
DrivingPolicy make_driving_policy(const PolicyOptions& options);

// `sarad collect --policy greedy:RUN_DIR`: a behaviour policy of the run's
// agent, with a uniform random action at rate `epsilon`; sets `env` to the
// run's env. Throws InputError on a bad run or checkpoint.
safety::PolicyFactory greedy_behaviour_policy(const std::string& run_dir, double epsilon, sim::EnvConfig* env);

// The policy's actions alone, for train::evaluate.
Policy actions_of(const DrivingPolicy& policy);

// One episode from reset(seed) under the policy, every frame recorded, each
// decision with the LLM expert's scene text of its state.
render::Recording record_driving_episode(const DrivingPolicy& policy, uint64_t seed, const std::string& title);

}  // namespace sarad::train
