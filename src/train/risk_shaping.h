// Risk shaping of a training run (module train, a part: train/part.h):
// potential-based reward shaping with Phi(s) = -w * the predicted risk of
// the safest action in s (w: [agent] risk_shaping), so the learner learns
// r + gamma * Phi(s') - Phi(s), with Phi = 0 once an episode ended. No
// sections: Phi is a function of an env's state, computed again after a
// resume.
#pragma once

#include <optional>
#include <vector>

#include "safety/shield.h"
#include "train/env_driver.h"
#include "train/part.h"

namespace sarad::train {

class RiskShaping : public Part {
 public:
  // `shield` gives the risk (REQUIRES: it outlives this part).
  RiskShaping(const Run& run, EnvDriver& envs, safety::Shield& shield);

  // Phi of each env's state, where not known yet.
  void before_step(Round* round) override;
  // Shapes env `env`'s turn reward.
  void after_step(Round* round, size_t env) override;

 private:
  double potential(size_t env);

  const Run& run_;
  EnvDriver& envs_;
  safety::Shield& shield_;
  std::vector<std::optional<double>> potential_;  // per env: Phi of its current state, once computed
};

}  // namespace sarad::train
