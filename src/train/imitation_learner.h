// The imitation part of a training run (module train): the expert's
// (state, action) pairs, the attention discriminator trained on them
// against the agent's own pairs, and the imitation reward of each DQN batch
// (R = R_origin + beta * (-log(1 - D(s, a) + eta))).
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "base/blob_file.h"
#include "imitation/discriminator.h"
#include "rl/dqn_learner.h"
#include "rl/replay_buffer.h"
#include "train/config.h"
#include "train/counts.h"
#include "train/part.h"

namespace sarad::train {

// The DQN learner's companion (rl/dqn_learner.h): it trains beside the
// Q-network on each of its batches. As a part of the run (train/part.h) it
// keeps the round's expert decisions as pairs labelled 1; its sections are
// "imitation.v1.{discriminator,pairs,counts}".
class ImitationLearner : public rl::BatchCompanion, public Part {
 public:
  ImitationLearner(const TrainConfig& config, int obs_dim);

  void before_step(Round* round) override;
  // beta * R_imit of `batch` under the current discriminator; draws the
  // pairs of the next discriminator step from `replay` (the agent's, labelled
  // 0) and the expert's pairs, setting `train_discriminator` when both exist.
  std::vector<float> bonus(const rl::Batch& batch, const rl::ReplayBuffer& replay, std::mt19937_64* rng,
                           bool* train_discriminator) override;
  // One discriminator step on the pairs the last bonus() drew (may run
  // beside the DQN update).
  void train_step() override;

  void save(Sections* sections) override;
  void load(const Sections& sections) override;
  void summary(nlohmann::json* out) const override;  // "imitation"

 private:
  double beta_;
  int batch_size_;
  rl::ReplayBuffer pairs_;  // (state, expert action); next_obs unused
  imitation::Discriminator discriminator_;
  rl::Batch expert_batch_, agent_batch_;
  ImitationCounts counts_;
};

}  // namespace sarad::train
