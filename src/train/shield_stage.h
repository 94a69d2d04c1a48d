// The shield stage of a training run (module train, a part: train/part.h):
// the shield screens the round's proposals (all, or the expert's, by
// [shield] mode), an annealed threshold follows the agent's own risk, and a
// replaced proposal is logged to shield.jsonl and, with penalize_proposals,
// marked for the learner's penalty buffer. Its sections:
// "shield.v1.counts" and, with an annealed threshold, "shield.v1.agent_risk".
#pragma once

#include <memory>
#include <optional>

#include "safety/shield.h"
#include "train/env_driver.h"
#include "train/part.h"

namespace sarad::train {

class ShieldStage : public Part {
 public:
  // The shield of run.config over `envs`' envs (throws InputError on a bad
  // predictor).
  ShieldStage(const Run& run, EnvDriver& envs);

  safety::Shield& shield() { return *shield_; }

  // Screens every turn in env order; an intervention replaces its action
  // and makes it source kShield.
  void before_step(Round* round) override;
  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "shield"

 private:
  const Run& run_;
  EnvDriver& envs_;
  std::unique_ptr<safety::Shield> shield_;
  std::optional<safety::ThresholdSchedule> threshold_schedule_;  // an annealed shield threshold
};

}  // namespace sarad::train
