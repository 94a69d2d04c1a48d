// The learner of a training run (module train, a part: train/part.h): the
// config's rl::Algorithm (DQN or PPO), the round's choices, the transitions
// it observes (a proposal the shield penalized first) and its updates. Its
// sections are the algorithm's (rl/dqn_learner.cpp, rl/ppo.cpp).
#pragma once

#include <memory>
#include <vector>

#include "rl/algorithm.h"
#include "train/part.h"

namespace sarad::rl {
class BatchCompanion;
}

namespace sarad::train {

// The config's algorithm, its weights from the run's torch stream and its
// draws from its own streams; `companion` (DQN only) may be null.
std::unique_ptr<rl::Algorithm> make_learner(const TrainConfig& config, rl::BatchCompanion* companion);

class Learner : public Part {
 public:
  // `companion` as for make_learner; it must outlive this part.
  Learner(const Run& run, rl::BatchCompanion* companion);

  // Every turn's choice, in one batch over the round's observations.
  void act(Round* round);
  // Trains when it is due after the round; returns the gradient steps taken.
  int update();

  // Observes env `env`'s transition (with the turn's reward).
  void after_step(Round* round, size_t env) override;
  void save(Sections* sections) override { algorithm_->save(sections); }
  void load(const Sections& sections) override { algorithm_->load(sections); }
  // "algorithm", "exploration", and the algorithm's own ("ppo", or DQN's at the top)
  void summary(nlohmann::json* out) const override;

 private:
  const Run& run_;
  std::unique_ptr<rl::Algorithm> algorithm_;
  std::vector<rl::Choice> choices_;  // this round's
};

}  // namespace sarad::train
