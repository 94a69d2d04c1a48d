#include "train/risk_shaping.h"

#include <algorithm>

namespace sarad::train {

RiskShaping::RiskShaping(const Run& run, EnvDriver& envs, safety::Shield& shield)
    : run_(run), envs_(envs), shield_(shield), potential_(envs.size()) {}

double RiskShaping::potential(size_t env) {
  const safety::Situation s = safety::situation_of(envs_.env(env));
  double lowest = 1;
  for (int a : s.available) lowest = std::min(lowest, shield_.risk(s, a));
  return -run_.config.agent.risk_shaping * lowest;
}

void RiskShaping::before_step(Round* round) {
  for (size_t i = 0; i < round->turns.size(); ++i) {
    if (!potential_[i]) potential_[i] = potential(i);
  }
}

void RiskShaping::after_step(Round* round, size_t env) {
  // the env holds s' unless the episode ended (then it has reset): Phi = 0 there
  const bool done = round->result->done(static_cast<int>(env));
  const double next = done ? 0.0 : potential(env);
  round->turns[env].reward += run_.config.agent.dqn.gamma * next - *potential_[env];
  potential_[env] = done ? std::nullopt : std::optional<double>(next);
}

}  // namespace sarad::train
