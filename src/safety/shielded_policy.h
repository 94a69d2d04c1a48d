// The shield as a decorator of any policy: every decision is screened
// before it executes (safety/shield.h); a risky one is replaced by the
// shield's fallback.
#pragma once

#include <memory>
#include <string>

#include "policy/policy.h"
#include "safety/shield.h"

namespace sarad::safety {

class ShieldedPolicy final : public policy::Policy {
 public:
  ShieldedPolicy(std::unique_ptr<policy::Policy> inner, std::shared_ptr<Shield> shield);

  // The inner decision with the shield's risk; when the shield intervenes,
  // its action, source "shield", the inner action as `proposed` and the
  // reason (shield_reason_name) as the note.
  policy::Decision decide(const sim::HighwayEnv& env) override;
  std::string report() const override { return inner_->report(); }

 private:
  std::unique_ptr<policy::Policy> inner_;
  std::shared_ptr<Shield> shield_;
};

}  // namespace sarad::safety
