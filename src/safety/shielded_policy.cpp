#include "safety/shielded_policy.h"

#include <utility>

#include "safety/features.h"

namespace sarad::safety {

ShieldedPolicy::ShieldedPolicy(std::unique_ptr<policy::Policy> inner, std::shared_ptr<Shield> shield)
    : inner_(std::move(inner)), shield_(std::move(shield)) {}

policy::Decision ShieldedPolicy::decide(const sim::HighwayEnv& env) {
  policy::Decision d = inner_->decide(env);
  const ShieldVerdict verdict = shield_->screen(situation_of(env), d.action);
  d.risk = verdict.risk;
  if (verdict.intervened) {
    d.proposed = d.action;
    d.action = verdict.action;
    d.source = "shield";
    d.note = shield_reason_name(verdict.reason);
  }
  return d;
}

}  // namespace sarad::safety
