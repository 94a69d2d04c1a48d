// Any expert (the rule expert, the LLM expert, the planner) as a policy:
// its decision for the env's current state, taken as step 0 of a fresh
// context.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "expert/expert.h"
#include "policy/policy.h"

namespace sarad::expert {

class ExpertPolicy : public policy::Policy {
 public:
  // `source`: the Decision's source; empty: the expert's own
  // (action_source_name: "expert", "memory" or "fallback").
  explicit ExpertPolicy(std::shared_ptr<Expert> expert, std::string source = "");

  // The action, its source and the expert's rationale as the note.
  policy::Decision decide(const sim::HighwayEnv& env) override;

  Expert& expert() { return *expert_; }
  const DecisionTally& tally() const { return tally_; }
  const std::vector<double>& latencies_s() const { return latencies_s_; }  // per decision that asked an LLM [s]
  double seconds() const { return seconds_; }                              // wall time of all decisions [s]

 private:
  std::shared_ptr<Expert> expert_;
  std::string source_;
  DecisionTally tally_;
  std::vector<double> latencies_s_;
  double seconds_ = 0;
};

}  // namespace sarad::expert
